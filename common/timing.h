#pragma once
/// Wall-clock timing of a stage.

#include <chrono>

namespace traytwin {

/// Seconds of the steady clock since `since`.
inline double SecondsSince(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

}  // namespace traytwin

#pragma once
/// What perception/pipeline.cc and perception/pipeline_fit.cc share: the clock the stage times
/// are taken by.

#include <chrono>

namespace traytwin::perception {

using Clock = std::chrono::steady_clock;

/// Milliseconds since `since`.
inline double Ms(Clock::time_point since) {
  return std::chrono::duration<double, std::milli>(Clock::now() - since).count();
}

}  // namespace traytwin::perception

#pragma once
// For the tests of input readers: the message of the InputError a reader throws, and paths that
// are not regular files, which every reader must refuse.

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <functional>
#include <future>
#include <string>

#include "common/errors.h"

namespace traytwin::test_files {

// The message of the InputError that `read` throws, or "no error".
inline std::string ErrorOf(const std::function<void()>& read) {
  try {
    read();
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

// A FIFO at a fresh temporary path (any older file there removed).
inline std::string MakeFifo(const std::string& name) {
  const std::string path =
      (std::filesystem::temp_directory_path() / ("traytwin_fifo_" + name)).string();
  std::filesystem::remove(path);
  if (::mkfifo(path.c_str(), 0600) != 0) return "";
  return path;
}

// ErrorOf(load), for a `load` that must not block: one that waits
// on `path` (a FIFO) for a writer is released after 10 s by a writer opened here, and then
// gives "blocked on the FIFO".
inline std::string ErrorWithoutBlocking(const std::string& path,
                                        const std::function<void()>& load) {
  auto result = std::async(std::launch::async, [&load] { return ErrorOf(load); });
  if (result.wait_for(std::chrono::seconds(10)) == std::future_status::timeout) {
    const int fd = ::open(path.c_str(), O_WRONLY | O_NONBLOCK);
    if (fd >= 0) ::close(fd);
    result.get();
    return "blocked on the FIFO";
  }
  return result.get();
}

}  // namespace traytwin::test_files

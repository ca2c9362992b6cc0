#pragma once
/// Errors shared by every traytwin library.
///
/// Three kinds of failure are told apart:
/// - `InputError`: the user gave something the program cannot use (a scene file, a frame on
///   disk, a command-line value). Its message names the file, the line, the key and the
///   allowed values, so the user can fix the input without reading code.
/// - `IoError`: the machine failed an operation on a file (a full disk, a read-only file
///   system, a missing permission): nothing is wrong with the input, and the same command may
///   work once the fault is cleared.
/// - `TT_DEMAND(cond)`: an always-on invariant of the code itself; it throws
///   `std::logic_error` naming the source location, and means a bug in traytwin.

#include <stdexcept>
#include <string>

namespace traytwin {

/// Bad user input. `what()` reads "file:line: key: message" (parts that are unknown are left
/// out), the format compilers use, so editors can jump to the place.
class InputError : public std::runtime_error {
 public:
  InputError(std::string file, int line, std::string key, std::string message);
  explicit InputError(std::string message) : InputError("", 0, "", std::move(message)) {}

  const std::string& file() const { return file_; }
  /// 1-based line, or 0 when not known.
  int line() const { return line_; }
  const std::string& key() const { return key_; }
  const std::string& message() const { return message_; }

 private:
  std::string file_, key_, message_;
  int line_;
};

/// A failed operation on a file. `what()` reads "path: operation: reason", the reason being the
/// system's (strerror) when the failure came with an errno.
class IoError : public std::runtime_error {
 public:
  /// `operation` says what failed ("cannot write", "fsync failed"); `error_number` is errno.
  IoError(std::string path, const std::string& operation, int error_number);
  /// A message already complete.
  IoError(std::string path, const std::string& message);

  const std::string& path() const { return path_; }
  /// errno of the failure, or 0.
  int error_number() const { return error_number_; }

 private:
  std::string path_;
  int error_number_ = 0;
};

/// printf of one or two numbers into a message ("%.1f mm off, %.0f points").
std::string Format(const char* fmt, double a, double b = 0);

/// Formats "file:line: key: message" leaving out empty parts.
std::string FormatLocation(const std::string& file, int line, const std::string& key,
                           const std::string& message);

[[noreturn]] void DemandFailed(const char* condition, const char* file, int line);

}  // namespace traytwin

#define TT_DEMAND(condition)                                                    \
  do {                                                                          \
    if (!(condition)) ::traytwin::DemandFailed(#condition, __FILE__, __LINE__); \
  } while (0)

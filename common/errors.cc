#include "common/errors.h"

#include <cstdio>
#include <cstring>

namespace traytwin {

std::string Format(const char* fmt, double a, double b) {
  char buf[256];
  std::snprintf(buf, sizeof buf, fmt, a, b);
  return buf;
}

std::string FormatLocation(const std::string& file, int line, const std::string& key,
                           const std::string& message) {
  std::string out;
  if (!file.empty()) {
    out += file;
    if (line > 0) out += ":" + std::to_string(line);
    out += ": ";
  }
  if (!key.empty()) out += key + ": ";
  return out + message;
}

InputError::InputError(std::string file, int line, std::string key, std::string message)
    : std::runtime_error(FormatLocation(file, line, key, message)),
      file_(std::move(file)),
      key_(std::move(key)),
      message_(std::move(message)),
      line_(line) {}

IoError::IoError(std::string path, const std::string& operation, int error_number)
    : std::runtime_error(path + ": " + operation + ": " + std::strerror(error_number)),
      path_(std::move(path)),
      error_number_(error_number) {}

IoError::IoError(std::string path, const std::string& message)
    : std::runtime_error(path + ": " + message), path_(std::move(path)) {}

void DemandFailed(const char* condition, const char* file, int line) {
  throw std::logic_error(std::string("internal error: TT_DEMAND(") + condition + ") failed at " +
                         file + ":" + std::to_string(line));
}

}  // namespace traytwin

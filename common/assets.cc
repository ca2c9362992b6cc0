#include "common/assets.h"

#include <cstdlib>
#include <filesystem>
#include <system_error>

#ifndef TRAYTWIN_SOURCE_ASSETS_DIR
#define TRAYTWIN_SOURCE_ASSETS_DIR "assets"
#endif
#ifndef TRAYTWIN_SOURCE_SCRIPTS_DIR
#define TRAYTWIN_SOURCE_SCRIPTS_DIR "scripts"
#endif

namespace traytwin {

namespace fs = std::filesystem;

std::string InstalledDataDir() {
  // Linux names the running program's file in /proc; a program whose file cannot be read there
  // is treated as not installed
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec || exe.empty()) return "";
  const fs::path data = exe.parent_path().parent_path() / "share" / "traytwin";
  return fs::is_directory(data, ec) ? data.string() : "";
}

std::string AssetsDir() {
  if (const char* env = std::getenv("TRAYTWIN_ASSETS")) return env;
  const std::string installed = InstalledDataDir();
  return installed.empty() ? TRAYTWIN_SOURCE_ASSETS_DIR : installed + "/assets";
}

std::string ScriptsDir() {
  const std::string installed = InstalledDataDir();
  return installed.empty() ? TRAYTWIN_SOURCE_SCRIPTS_DIR : installed + "/scripts";
}

}  // namespace traytwin

#include "common/assets.h"

#include <cstdlib>

#ifndef TRAYTWIN_SOURCE_ASSETS_DIR
#define TRAYTWIN_SOURCE_ASSETS_DIR "assets"
#endif

namespace traytwin {

std::string AssetsDir() {
  if (const char* env = std::getenv("TRAYTWIN_ASSETS")) return env;
  return TRAYTWIN_SOURCE_ASSETS_DIR;
}

}  // namespace traytwin

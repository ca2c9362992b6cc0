#pragma once
/// Where the project's shipped files (meshes, the trained detector) are found.

#include <string>

namespace traytwin {

/// The project's assets/ folder: $TRAYTWIN_ASSETS, else the source tree's.
std::string AssetsDir();

}  // namespace traytwin

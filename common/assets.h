#pragma once
/// Where the project's shipped files are found: the part meshes and the trained detector
/// (assets/), and the scripts the tool runs (scripts/plot_report.py).
///
/// An installed program (`cmake --install`, README "Installing") finds them under its own
/// prefix, `<prefix>/share/traytwin/`, where `<prefix>` is the folder above the one that holds
/// the running program (`<prefix>/bin/traytwin`); a program that is not installed, such as the
/// build tree's, finds them in the source tree it was built from.

#include <string>

namespace traytwin {

/// `<prefix>/share/traytwin` when the running program lies in `<prefix>/bin` (or any folder
/// one below `<prefix>`) and that folder exists; empty otherwise.
std::string InstalledDataDir();

/// The assets/ folder: $TRAYTWIN_ASSETS, else the installed one (InstalledDataDir()/assets),
/// else the source tree's.
std::string AssetsDir();

/// The scripts/ folder: the installed one (InstalledDataDir()/scripts), else the source tree's.
std::string ScriptsDir();

}  // namespace traytwin

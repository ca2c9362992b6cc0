#pragma once
// Paths to the project's scenes for tests.

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

namespace traytwin::sim::test_scenes {

inline std::string SceneFile(const std::string& name) {
  return std::string(TRAYTWIN_SOURCE_DIR) + "/scenes/" + name;
}

/// Every scene file in scenes/, sorted.
inline std::vector<std::string> AllSceneFiles() {
  std::vector<std::string> files;
  for (const auto& e :
       std::filesystem::directory_iterator(std::string(TRAYTWIN_SOURCE_DIR) + "/scenes")) {
    if (e.path().extension() == ".yaml") files.push_back(e.path().string());
  }
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace traytwin::sim::test_scenes

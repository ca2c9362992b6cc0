#pragma once
// What the campaign tests share: the CLI helpers they use, a small scene, and the records of a
// results file.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "tests/apps/cli_helpers.h"

namespace traytwin::campaign_test {

namespace fs = std::filesystem;
using cli_test::CliRun;
using cli_test::Scratch;
using cli_test::Slurp;
using cli_test::Traytwin;

// A 3 x 3 tray: a configuration takes a fraction of a second with the geometric scorer.
inline fs::path SmallScene(const fs::path& dir) {
  const fs::path scene = dir / "small.yaml";
  std::ofstream(scene) << "seed: 4\ntray:\n  rows: 3\n  cols: 3\n";
  return scene;
}

// config -> record, the run-to-run timings removed.
inline std::map<int, nlohmann::json> Records(const fs::path& file) {
  std::map<int, nlohmann::json> out;
  std::istringstream in(Slurp(file));
  for (std::string line; std::getline(in, line);) {
    nlohmann::json j = nlohmann::json::parse(line);
    j.erase("timing");
    const int config = j.at("config");
    EXPECT_TRUE(out.emplace(config, j).second) << "configuration " << config << " recorded twice";
  }
  return out;
}

inline int Lines(const fs::path& file) {
  std::istringstream in(Slurp(file));
  int n = 0;
  for (std::string line; std::getline(in, line);) n += !line.empty();
  return n;
}

}  // namespace traytwin::campaign_test

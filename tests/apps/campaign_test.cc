// Stress runs, sweeps, shards, merge, replay and resume after kills, as a user runs them.

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <regex>
#include <set>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/apps/cli_helpers.h"

namespace traytwin {
namespace {

using cli_test::CliRun;
using cli_test::Scratch;
using cli_test::Slurp;
using cli_test::Traytwin;
namespace fs = std::filesystem;

// A 3 x 3 tray: a configuration takes a fraction of a second with the geometric scorer.
fs::path SmallScene(const fs::path& dir) {
  const fs::path scene = dir / "small.yaml";
  std::ofstream(scene) << "seed: 4\ntray:\n  rows: 3\n  cols: 3\n";
  return scene;
}

// config -> record, the run-to-run timings removed.
std::map<int, nlohmann::json> Records(const fs::path& file) {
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

int Lines(const fs::path& file) {
  std::istringstream in(Slurp(file));
  int n = 0;
  for (std::string line; std::getline(in, line);) n += !line.empty();
  return n;
}

TEST(Campaign, StressRecordsEveryConfigurationWithItsSeedAndReplaysOne) {
  const fs::path dir = Scratch("stress");
  const fs::path scene = SmallScene(dir);
  const CliRun r = Traytwin("stress --scene " + scene.string() + " --configs 6 --jobs 2 --out " + (dir / "a").string(), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const auto a = Records(dir / "a/results.jsonl");
  ASSERT_EQ(a.size(), 6u);
  std::set<int> seeds;
  for (const auto& [config, j] : a) {
    EXPECT_FALSE(j.contains("error")) << j.dump();
    EXPECT_EQ(j.at("summary").at("parts"), 9);
    seeds.insert(j.at("seed").get<int>());
  }
  EXPECT_EQ(seeds.size(), 6u);  // each configuration its own seed
  for (const char* f : {"summary.csv", "parts.csv", "report.md", "campaign.json", "scenes/cell_000.yaml"}) {
    EXPECT_TRUE(fs::exists(dir / "a" / f)) << f;
  }
  // one job gives the same records as two
  ASSERT_EQ(Traytwin("stress --scene " + scene.string() + " --configs 6 --jobs 1 --out " + (dir / "b").string(), dir).status, 0);
  EXPECT_EQ(Records(dir / "b/results.jsonl"), a);
  // a configuration re-run alone gives its recorded result
  const CliRun replay = Traytwin("replay " + (dir / "a").string() + " 4", dir);
  EXPECT_EQ(replay.status, 0) << replay.out << replay.err;
  EXPECT_TRUE(std::regex_search(replay.out, std::regex("identical"))) << replay.out;
  EXPECT_TRUE(std::regex_search(replay.out, std::regex("traytwin run --scene .*cell_000\\.yaml --seed \\d+"))) << replay.out;
  // running the finished command again runs nothing and duplicates nothing
  ASSERT_EQ(Traytwin("stress --scene " + scene.string() + " --configs 6 --jobs 2 --out " + (dir / "a").string(), dir).status, 0);
  EXPECT_EQ(Lines(dir / "a/results.jsonl"), 6);
  // another campaign in the same directory is refused
  const CliRun other = Traytwin("stress --scene " + scene.string() + " --configs 7 --out " + (dir / "a").string(), dir);
  EXPECT_EQ(other.status, 2);
  EXPECT_TRUE(std::regex_search(other.err, std::regex("holds a different campaign"))) << other.err;
}

TEST(Campaign, ShardsTogetherEqualOneUnshardedRunAndMergeChecksThem) {
  const fs::path dir = Scratch("shards");
  const fs::path scene = SmallScene(dir);
  const std::string base = "stress --scene " + scene.string() + " --configs 7 --out ";
  ASSERT_EQ(Traytwin(base + (dir / "whole").string(), dir).status, 0);
  for (int k = 0; k < 3; ++k) {
    const CliRun r = Traytwin(base + (dir / "sharded").string() + " --shard " + std::to_string(k) + "/3", dir);
    ASSERT_EQ(r.status, 0) << r.err;
    if (k == 1) {
      // two of three shards: merge names what is missing
      const CliRun partial = Traytwin("merge " + (dir / "sharded").string() + " --out " + (dir / "merged").string(), dir);
      EXPECT_EQ(partial.status, 2);
      EXPECT_TRUE(std::regex_search(partial.err, std::regex("2 of 7 configurations are missing: 2, 5"))) << partial.err;
    }
  }
  EXPECT_EQ(Lines(dir / "sharded/results.0-of-3.jsonl"), 3);  // 0, 3, 6
  EXPECT_EQ(Lines(dir / "sharded/results.2-of-3.jsonl"), 2);  // 2, 5
  const CliRun merged = Traytwin("merge " + (dir / "sharded").string() + " --out " + (dir / "merged").string(), dir);
  ASSERT_EQ(merged.status, 0) << merged.err;
  EXPECT_EQ(Records(dir / "merged/results.jsonl"), Records(dir / "whole/results.jsonl"));
  // the shard variables of a Slurm job array are picked up
  const CliRun slurm = Traytwin(std::string("") + base + (dir / "slurm").string(), dir);
  ASSERT_EQ(slurm.status, 0);
  ASSERT_EQ(std::system(("cd " + dir.string() + " && SLURM_ARRAY_TASK_ID=1 SLURM_ARRAY_TASK_COUNT=3 SLURM_ARRAY_TASK_MIN=0 " +
                         std::string(TRAYTWIN_BINARY) + " " + base + (dir / "array").string() + " > /dev/null 2>&1")
                            .c_str()),
            0);
  EXPECT_EQ(Lines(dir / "array/results.1-of-3.jsonl"), 2);  // 1, 4
  // a doubled configuration is refused
  fs::copy_file(dir / "sharded/results.0-of-3.jsonl", dir / "sharded/results.extra.jsonl");
  const CliRun doubled = Traytwin("merge " + (dir / "sharded").string() + " --out " + (dir / "merged2").string(), dir);
  EXPECT_EQ(doubled.status, 2);
  EXPECT_TRUE(std::regex_search(doubled.err, std::regex("3 configuration\\(s\\) appear twice"))) << doubled.err;
}

// Killed twice with SIGKILL mid-run and resumed, the run ends with every configuration exactly
// once and the same records as an uninterrupted run; a crashing configuration is recorded and
// the others go on.
TEST(Campaign, SurvivesKillsAndCrashesWithoutLosingOrDoublingResults) {
  const fs::path dir = Scratch("kills");
  const fs::path scene = SmallScene(dir);
  const int n = 24;
  const std::string cmd = std::string(TRAYTWIN_BINARY) + " stress --scene " + scene.string() + " --configs " +
                          std::to_string(n) + " --jobs 2 --out " + (dir / "run").string();
  const fs::path results = dir / "run/results.jsonl";
  for (int kill = 0; kill < 2; ++kill) {
    const int before = fs::exists(results) ? Lines(results) : 0;
    const std::string bg = "cd " + dir.string() + " && (" + cmd + " > /dev/null 2>&1 & echo $! > pid)";
    ASSERT_EQ(std::system(bg.c_str()), 0);
    const pid_t pid = std::stoi(Slurp(dir / "pid"));
    for (int wait = 0; wait < 600 && (!fs::exists(results) || Lines(results) < before + 4); ++wait) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    if (kill == 0) {
      // a second run of the same configurations meanwhile is refused
      const CliRun twice = Traytwin(cmd.substr(std::string(TRAYTWIN_BINARY).size() + 1), dir);
      EXPECT_EQ(twice.status, 2);
      EXPECT_TRUE(std::regex_search(twice.err, std::regex("another traytwin is running these configurations"))) << twice.err;
    }
    ASSERT_EQ(::kill(pid, SIGKILL), 0);
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    ASSERT_LT(Lines(results), n) << "the run finished before it could be killed";
  }
  // a torn last line, as a kill in the middle of a write would leave
  std::ofstream(results, std::ios::app) << "{\"config\": 9, \"seed\"";
  const CliRun resumed = Traytwin(cmd.substr(std::string(TRAYTWIN_BINARY).size() + 1), dir);
  ASSERT_EQ(resumed.status, 0) << resumed.err;
  EXPECT_TRUE(std::regex_search(resumed.err, std::regex("1 torn or unreadable line"))) << resumed.err;
  const auto got = Records(results);
  EXPECT_EQ(got.size(), static_cast<size_t>(n));
  ASSERT_EQ(Traytwin("stress --scene " + scene.string() + " --configs " + std::to_string(n) + " --jobs 2 --out " +
                         (dir / "clean").string(),
                     dir)
                .status,
            0);
  EXPECT_EQ(got, Records(dir / "clean/results.jsonl"));

  // configuration 3 crashes its worker: recorded with the signal, the rest go on
  const std::string crash = "cd " + dir.string() + " && TRAYTWIN_CRASH_CONFIG=3 " + std::string(TRAYTWIN_BINARY) +
                            " stress --scene " + scene.string() + " --configs 6 --jobs 2 --out " +
                            (dir / "crash").string() + " > /dev/null 2>&1";
  ASSERT_EQ(std::system(crash.c_str()), 0);
  const auto crashed = Records(dir / "crash/results.jsonl");
  ASSERT_EQ(crashed.size(), 6u);
  EXPECT_TRUE(std::regex_search(crashed.at(3).value("error", ""), std::regex("worker died: signal 6"))) << crashed.at(3);
  for (int i : {0, 1, 2, 4, 5}) EXPECT_TRUE(crashed.at(i).contains("summary")) << i;
}

TEST(Campaign, SweepRunsEveryCellAndRefusesBadKeysBeforeRunning) {
  const fs::path dir = Scratch("sweep");
  SmallScene(dir);
  std::ofstream(dir / "sweep.yaml") << "base: small.yaml\nconfigs_per_cell: 2\ngrid:\n"
                                       "  tray.hole_diameter_mm: [14, 15]\n  tilt.max_deg: [5, 12]\n";
  const CliRun r = Traytwin("sweep " + (dir / "sweep.yaml").string() + " --out " + (dir / "out").string(), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(Lines(dir / "out/results.jsonl"), 8);
  const std::string csv = Slurp(dir / "out/summary.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 5);  // header + 4 cells
  EXPECT_NE(csv.find("tray.hole_diameter_mm,tilt.max_deg"), std::string::npos) << csv;
  EXPECT_TRUE(fs::exists(dir / "out/scenes/cell_003.yaml"));

  std::ofstream(dir / "bad_key.yaml") << "base: small.yaml\ngrid:\n  tray.hole_size_mm: [14, 15]\n";
  const CliRun bad = Traytwin("sweep " + (dir / "bad_key.yaml").string() + " --out " + (dir / "bad").string(), dir);
  EXPECT_EQ(bad.status, 2);
  EXPECT_TRUE(std::regex_search(bad.err, std::regex(R"(bad_key\.yaml:3: tray\.hole_size_mm: is not a scene key)"))) << bad.err;
  std::ofstream(dir / "bad_value.yaml") << "base: small.yaml\ngrid:\n  tilt.max_deg: [5, 40]\n";
  const CliRun impossible = Traytwin("sweep " + (dir / "bad_value.yaml").string() + " --out " + (dir / "bad").string(), dir);
  EXPECT_EQ(impossible.status, 2);
  EXPECT_TRUE(std::regex_search(impossible.err, std::regex(R"(cell 1 \(tilt\.max_deg = 40\): .*tilt\.max_deg: 40 is impossible)"))) << impossible.err;
  EXPECT_FALSE(fs::exists(dir / "bad"));
}

}  // namespace
}  // namespace traytwin

// Stress runs, shards, merge, replay and resume after kills, as a user runs them (sweeps:
// campaign_sweep_test.cc).

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <thread>

#include "tests/apps/campaign_helpers.h"
#include "tests/apps/cli_helpers.h"

namespace traytwin::campaign_test {
namespace {

using cli_test::TraytwinWithFileLimit;
using ::testing::HasSubstr;
using ::testing::Not;

// config -> its records in the file's order, timings removed.
std::map<int, std::vector<nlohmann::json>> AllRecords(const fs::path& file) {
  std::map<int, std::vector<nlohmann::json>> out;
  std::istringstream in(Slurp(file));
  for (std::string line; std::getline(in, line);) {
    nlohmann::json j = nlohmann::json::parse(line);
    j.erase("timing");
    out[j.at("config").get<int>()].push_back(j);
  }
  return out;
}

// Lines that end with a newline: the records wholly on disk.
int CompleteLines(const fs::path& file) {
  const std::string text = Slurp(file);
  return static_cast<int>(std::count(text.begin(), text.end(), '\n'));
}

TEST(Campaign, StressRecordsEveryConfigurationWithItsSeedAndReplaysOne) {
  const fs::path dir = Scratch("stress");
  const fs::path scene = SmallScene(dir);
  const CliRun r = Traytwin(
      "stress --scene " + scene.string() + " --configs 6 --jobs 2 --out " + (dir / "a").string(),
      dir);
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
  for (const char* f : {"summary.csv", "parts.csv", "report.md", "report.html", "campaign.json",
                        "scenes/cell_000.yaml"}) {
    EXPECT_TRUE(fs::exists(dir / "a" / f)) << f;
  }
  // report.html's heat map: each hole's parts and successes as the records count them
  std::map<std::pair<int, int>, std::pair<int, int>> holes;  // -> parts, picked
  for (const auto& [config, j] : a) {
    for (const auto& p : j.at("parts")) {
      auto& [parts, picked] = holes[{p.at("hole")[0].get<int>(), p.at("hole")[1].get<int>()}];
      ++parts;
      picked += p.at("success").get<bool>() ? 1 : 0;
    }
  }
  ASSERT_EQ(holes.size(), 9u);
  const std::string html = Slurp(dir / "a/report.html");
  for (const auto& [hole, counts] : holes) {
    const std::string title = "[" + std::to_string(hole.first) + ", " +
                              std::to_string(hole.second) + "]: " + std::to_string(counts.second) +
                              " of " + std::to_string(counts.first) + " picked";
    EXPECT_THAT(html, HasSubstr(title));
  }
  // a gallery out of range is refused before anything is written
  const auto written = fs::last_write_time(dir / "a/report.html");
  const CliRun bad = Traytwin("report " + (dir / "a").string() + " --gallery 1001", dir);
  EXPECT_EQ(bad.status, 2);
  EXPECT_THAT(bad.err, HasSubstr("--gallery: 1001 is out of range; allowed [0, 1000]"));
  EXPECT_EQ(fs::last_write_time(dir / "a/report.html"), written);
  // one job gives the same records as two
  ASSERT_EQ(Traytwin("stress --scene " + scene.string() + " --configs 6 --jobs 1 --out " +
                         (dir / "b").string(),
                     dir)
                .status,
            0);
  EXPECT_EQ(Records(dir / "b/results.jsonl"), a);
  // a configuration re-run alone gives its recorded result
  const CliRun replay = Traytwin("replay " + (dir / "a").string() + " 4", dir);
  EXPECT_EQ(replay.status, 0) << replay.out << replay.err;
  EXPECT_TRUE(std::regex_search(replay.out, std::regex("identical"))) << replay.out;
  EXPECT_TRUE(std::regex_search(replay.out,
                                std::regex("traytwin run --scene .*cell_000\\.yaml --seed \\d+")))
      << replay.out;
  // running the finished command again runs nothing and duplicates nothing
  ASSERT_EQ(Traytwin("stress --scene " + scene.string() + " --configs 6 --jobs 2 --out " +
                         (dir / "a").string(),
                     dir)
                .status,
            0);
  EXPECT_EQ(Lines(dir / "a/results.jsonl"), 6);
  // another campaign in the same directory is refused
  const CliRun other = Traytwin(
      "stress --scene " + scene.string() + " --configs 7 --out " + (dir / "a").string(), dir);
  EXPECT_EQ(other.status, 2);
  EXPECT_TRUE(std::regex_search(other.err, std::regex("holds a different campaign"))) << other.err;
}

TEST(Campaign, ShardsTogetherEqualOneUnshardedRunAndMergeChecksThem) {
  const fs::path dir = Scratch("shards");
  const fs::path scene = SmallScene(dir);
  const std::string base = "stress --scene " + scene.string() + " --configs 7 --out ";
  ASSERT_EQ(Traytwin(base + (dir / "whole").string(), dir).status, 0);
  for (int k = 0; k < 3; ++k) {
    const CliRun r =
        Traytwin(base + (dir / "sharded").string() + " --shard " + std::to_string(k) + "/3", dir);
    ASSERT_EQ(r.status, 0) << r.err;
    if (k == 1) {
      // two of three shards: merge names what is missing
      const CliRun partial = Traytwin(
          "merge " + (dir / "sharded").string() + " --out " + (dir / "merged").string(), dir);
      EXPECT_EQ(partial.status, 2);
      EXPECT_TRUE(
          std::regex_search(partial.err, std::regex("2 of 7 configurations are missing: 2, 5")))
          << partial.err;
    }
  }
  EXPECT_EQ(Lines(dir / "sharded/results.0-of-3.jsonl"), 3);  // 0, 3, 6
  EXPECT_EQ(Lines(dir / "sharded/results.2-of-3.jsonl"), 2);  // 2, 5
  const CliRun merged =
      Traytwin("merge " + (dir / "sharded").string() + " --out " + (dir / "merged").string(), dir);
  ASSERT_EQ(merged.status, 0) << merged.err;
  EXPECT_EQ(Records(dir / "merged/results.jsonl"), Records(dir / "whole/results.jsonl"));
  // the shard variables of a Slurm job array are picked up
  const CliRun slurm = Traytwin(std::string("") + base + (dir / "slurm").string(), dir);
  ASSERT_EQ(slurm.status, 0);
  ASSERT_EQ(
      std::system(("cd " + dir.string() +
                   " && SLURM_ARRAY_TASK_ID=1 SLURM_ARRAY_TASK_COUNT=3 SLURM_ARRAY_TASK_MIN=0 " +
                   std::string(TRAYTWIN_BINARY) + " " + base + (dir / "array").string() +
                   " > /dev/null 2>&1")
                      .c_str()),
      0);
  EXPECT_EQ(Lines(dir / "array/results.1-of-3.jsonl"), 2);  // 1, 4
  // a doubled configuration is refused
  fs::copy_file(dir / "sharded/results.0-of-3.jsonl", dir / "sharded/results.extra.jsonl");
  const CliRun doubled =
      Traytwin("merge " + (dir / "sharded").string() + " --out " + (dir / "merged2").string(), dir);
  EXPECT_EQ(doubled.status, 2);
  EXPECT_TRUE(std::regex_search(doubled.err, std::regex("3 configuration\\(s\\) appear twice")))
      << doubled.err;
}

// Killed twice with SIGKILL mid-run and resumed, the run ends with every configuration exactly
// once and the same records as an uninterrupted run.
TEST(Campaign, SurvivesKillsWithoutLosingOrDoublingResults) {
  const fs::path dir = Scratch("kills");
  const fs::path scene = SmallScene(dir);
  const int n = 24;
  const std::string cmd = std::string(TRAYTWIN_BINARY) + " stress --scene " + scene.string() +
                          " --configs " + std::to_string(n) + " --jobs 2 --out " +
                          (dir / "run").string();
  const fs::path results = dir / "run/results.jsonl";
  for (int kill = 0; kill < 2; ++kill) {
    const int before = fs::exists(results) ? Lines(results) : 0;
    const std::string bg =
        "cd " + dir.string() + " && (" + cmd + " > /dev/null 2>&1 & echo $! > pid)";
    ASSERT_EQ(std::system(bg.c_str()), 0);
    const pid_t pid = std::stoi(Slurp(dir / "pid"));
    for (int wait = 0; wait < 600 && (!fs::exists(results) || Lines(results) < before + 4);
         ++wait) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    if (kill == 0) {
      // a second run of the same configurations meanwhile is refused
      const CliRun twice = Traytwin(cmd.substr(std::string(TRAYTWIN_BINARY).size() + 1), dir);
      EXPECT_EQ(twice.status, 2);
      EXPECT_TRUE(std::regex_search(twice.err,
                                    std::regex("another traytwin is running these configurations")))
          << twice.err;
    }
    ASSERT_EQ(::kill(pid, SIGKILL), 0);
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    ASSERT_LT(Lines(results), n) << "the run finished before it could be killed";
  }
  // a torn last line, as a kill in the middle of a write would leave
  std::ofstream(results, std::ios::app) << "{\"config\": 9, \"seed\"";
  const CliRun resumed = Traytwin(cmd.substr(std::string(TRAYTWIN_BINARY).size() + 1), dir);
  ASSERT_EQ(resumed.status, 0) << resumed.err;
  EXPECT_TRUE(std::regex_search(resumed.err, std::regex("1 torn or unreadable line")))
      << resumed.err;
  const auto got = Records(results);
  EXPECT_EQ(got.size(), static_cast<size_t>(n));
  ASSERT_EQ(Traytwin("stress --scene " + scene.string() + " --configs " + std::to_string(n) +
                         " --jobs 2 --out " + (dir / "clean").string(),
                     dir)
                .status,
            0);
  EXPECT_EQ(got, Records(dir / "clean/results.jsonl"));
}

// A full disk (here a file-size limit, past which a write fails with EFBIG as it would with
// ENOSPC) stops the run: exit 1, results.jsonl named, no report and no count of what is not on
// disk. Once the fault is gone the same command completes the campaign, each configuration
// once, as an unhindered run.
TEST(Campaign, FullDiskStopsTheRunAndTheSameCommandCompletesIt) {
  const fs::path dir = Scratch("disk_full");
  const fs::path scene = SmallScene(dir);
  // enough records that results.jsonl outgrows campaign.json, which holds every scene key
  const int n = 12;
  const std::string args =
      "stress --scene " + scene.string() + " --configs " + std::to_string(n) + " --jobs 2 --out ";
  ASSERT_EQ(Traytwin(args + (dir / "clean").string(), dir).status, 0);
  // a limit that campaign.json and each record pass and results.jsonl does not
  const auto manifest = fs::file_size(dir / "clean/campaign.json");
  const auto all = fs::file_size(dir / "clean/results.jsonl");
  const rlim_t limit = manifest + 4096;
  ASSERT_LT(limit + 2 * all / n, all) << "the records are too small for this test's limit";
  const CliRun full = TraytwinWithFileLimit(args + (dir / "full").string(), limit);
  EXPECT_EQ(full.status, 1) << full.err;
  EXPECT_THAT(full.err, HasSubstr("full/results.jsonl: cannot append the record of configuration"));
  EXPECT_THAT(full.err, HasSubstr("File too large"));
  EXPECT_THAT(full.err, HasSubstr("run the same command again to resume"));
  EXPECT_THAT(full.err,
              Not(HasSubstr(std::to_string(n) + "/" + std::to_string(n) + " configurations")));
  EXPECT_FALSE(fs::exists(dir / "full/report.md"));
  EXPECT_FALSE(fs::exists(dir / "full/summary.csv"));
  // what it says is on disk is: the whole lines of results.jsonl
  std::smatch m;
  ASSERT_TRUE(std::regex_search(
      full.err, m,
      std::regex("stopped with (\\d+) of " + std::to_string(n) + " configurations on disk")))
      << full.err;
  EXPECT_EQ(CompleteLines(dir / "full/results.jsonl"), std::stoi(m[1]));
  EXPECT_LT(std::stoi(m[1]), n);

  const CliRun resumed = Traytwin(args + (dir / "full").string(), dir);
  ASSERT_EQ(resumed.status, 0) << resumed.err;
  EXPECT_EQ(Lines(dir / "full/results.jsonl"), n);
  EXPECT_EQ(Records(dir / "full/results.jsonl"), Records(dir / "clean/results.jsonl"));
  EXPECT_TRUE(fs::exists(dir / "full/report.md"));
}

// A configuration whose worker dies (fault injection here; SIGKILL or the OOM killer alike) is
// recorded as a worker death and the others go on; the run exits 1 naming it. The same command
// retries it and says so; merge takes the retried result. Records written before records had
// `error_kind` are classed from their text: worker deaths and environment errors are retried,
// a configuration's own error is not.
TEST(Campaign, AKilledWorkersConfigurationIsRetriedOnResume) {
  const fs::path dir = Scratch("crash");
  const fs::path scene = SmallScene(dir);
  const std::string args = "stress --scene " + scene.string() + " --configs 6 --jobs 2 --out ";
  ASSERT_EQ(Traytwin(args + (dir / "clean").string(), dir).status, 0);
  const fs::path results = dir / "run/results.jsonl";
  const CliRun crashed = Traytwin(args + (dir / "run").string(), dir, "TRAYTWIN_CRASH_CONFIG=3");
  EXPECT_EQ(crashed.status, 1);
  EXPECT_THAT(crashed.err, HasSubstr("1 configuration(s) did not finish"));
  EXPECT_THAT(crashed.err, HasSubstr("): 3; run the same command again to retry them"));
  EXPECT_TRUE(fs::exists(dir / "run/report.md"));  // the report of what is there
  const auto first = Records(results);
  ASSERT_EQ(first.size(), 6u);
  EXPECT_EQ(first.at(3).value("error_kind", ""), "worker");
  EXPECT_THAT(first.at(3).value("error", ""), HasSubstr("worker died: signal 6"));
  for (int i : {0, 1, 2, 4, 5}) EXPECT_TRUE(first.at(i).contains("summary")) << i;

  const CliRun retried = Traytwin(args + (dir / "run").string(), dir);
  EXPECT_EQ(retried.status, 0) << retried.err;
  EXPECT_THAT(
      retried.err,
      HasSubstr(
          "retrying 1 configuration(s) recorded as worker deaths or environment errors: 3\n"));
  // the death stays in the log, superseded by the result
  const auto all = AllRecords(results);
  ASSERT_EQ(all.size(), 6u);
  ASSERT_EQ(all.at(3).size(), 2u);
  EXPECT_EQ(all.at(3)[0].value("error_kind", ""), "worker");
  const auto clean = Records(dir / "clean/results.jsonl");
  EXPECT_EQ(all.at(3)[1], clean.at(3));
  for (int i : {0, 1, 2, 4, 5}) EXPECT_EQ(all.at(i).size(), 1u) << i;
  // run again: nothing left to retry
  const CliRun done = Traytwin(args + (dir / "run").string(), dir);
  EXPECT_EQ(done.status, 0) << done.err;
  EXPECT_THAT(done.err, Not(HasSubstr("retrying")));
  EXPECT_EQ(Lines(results), 7);
  const CliRun merged =
      Traytwin("merge " + (dir / "run").string() + " --out " + (dir / "merged").string(), dir);
  ASSERT_EQ(merged.status, 0) << merged.err;
  EXPECT_EQ(Records(dir / "merged/results.jsonl"), clean);

  // records of an older traytwin, without error_kind
  const fs::path old = dir / "old";
  fs::create_directories(old);
  fs::copy_file(dir / "run/campaign.json", old / "campaign.json");
  std::ofstream log(old / "results.jsonl");
  for (int i : {0, 1, 2}) log << clean.at(i).dump() << "\n";
  const std::map<int, std::string> errors = {
      {3, "worker died: signal 9 (Killed)"},
      {4, "TRAYTWIN_GL: 'bogus' is not one of: auto, egl, osmesa"},
      {5, "MJCF does not compile: XML Error: attribute 'qpos' has too much data"}};
  for (const auto& [i, error] : errors) {
    nlohmann::json r = clean.at(i);
    for (const char* key : {"summary", "parts"}) r.erase(key);
    r["error"] = error;
    log << r.dump() << "\n";
  }
  log.close();
  const CliRun resumed = Traytwin(args + old.string(), dir);
  EXPECT_EQ(resumed.status, 0) << resumed.err;
  EXPECT_THAT(
      resumed.err,
      HasSubstr(
          "retrying 2 configuration(s) recorded as worker deaths or environment errors: 3, 4\n"));
  const auto now = AllRecords(old / "results.jsonl");
  EXPECT_EQ(now.at(3).back(), clean.at(3));
  EXPECT_EQ(now.at(4).back(), clean.at(4));
  ASSERT_EQ(now.at(5).size(), 1u);
  EXPECT_EQ(now.at(5)[0].value("error", ""), errors.at(5));
}

// --gl and TRAYTWIN_GL are checked before anything is written: a name that is none is bad
// input (2); a backend that cannot make a context is a failure (1), found before the first
// configuration, which is then never recorded as an error.
TEST(Campaign, OpenGlIsCheckedBeforeTheFirstConfiguration) {
  const fs::path dir = Scratch("gl");
  const fs::path scene = SmallScene(dir);
  const std::string args =
      "stress --scene " + scene.string() + " --configs 3 --out " + (dir / "out").string();
  const CliRun bogus = Traytwin(args + " --gl bogus", dir);
  EXPECT_EQ(bogus.status, 2);
  EXPECT_THAT(bogus.err, HasSubstr("--gl: 'bogus' is not one of: auto, egl, osmesa"));
  EXPECT_FALSE(fs::exists(dir / "out"));
  const CliRun env = Traytwin(args, dir, "TRAYTWIN_GL=bogus");
  EXPECT_EQ(env.status, 2);
  EXPECT_THAT(env.err, HasSubstr("TRAYTWIN_GL: 'bogus' is not one of"));
  EXPECT_FALSE(fs::exists(dir / "out"));
  // EGL through libglvnd (Debian's libEGL) with no vendor library to load
  const CliRun no_egl =
      Traytwin(args + " --gl egl", dir, "__EGL_VENDOR_LIBRARY_FILENAMES=/nonexistent.json");
  EXPECT_EQ(no_egl.status, 1) << no_egl.err;
  EXPECT_THAT(no_egl.err, HasSubstr("OpenGL (egl): no offscreen OpenGL context could be made"));
  EXPECT_THAT(no_egl.err, HasSubstr("no configuration was run"));
  EXPECT_FALSE(fs::exists(dir / "out"));
}

TEST(Campaign, MergeRefusesToWriteIntoOneOfItsInputs) {
  const fs::path dir = Scratch("merge_into_input");
  const fs::path scene = SmallScene(dir);
  for (int k = 0; k < 2; ++k) {
    const std::string shard = "s" + std::to_string(k);
    ASSERT_EQ(Traytwin("stress --scene " + scene.string() + " --configs 4 --shard " +
                           std::to_string(k) + "/2 --out " + (dir / shard).string(),
                       dir)
                  .status,
              0);
  }
  const std::string s0 = Slurp(dir / "s0/results.0-of-2.jsonl");
  for (const char* out : {"s0", "s1/.", "s1/../s0"}) {
    const CliRun full = Traytwin("merge " + (dir / "s0").string() + " " + (dir / "s1").string() +
                                     " --out " + (dir / out).string(),
                                 dir);
    EXPECT_EQ(full.status, 2) << out;
    EXPECT_THAT(full.err, HasSubstr("is one of the directories merged")) << out;
  }
  EXPECT_EQ(Slurp(dir / "s0/results.0-of-2.jsonl"), s0);
  EXPECT_FALSE(fs::exists(dir / "s0/results.jsonl"));
  EXPECT_FALSE(fs::exists(dir / "s1/results.jsonl"));
  const CliRun merged = Traytwin("merge " + (dir / "s0").string() + " " + (dir / "s1").string() +
                                     " --out " + (dir / "merged").string(),
                                 dir);
  ASSERT_EQ(merged.status, 0) << merged.err;
  EXPECT_EQ(Lines(dir / "merged/results.jsonl"), 4);
}

// A record whose key was renamed by hand is refused where it is read (report, resume, merge),
// naming the file, the line and the key.
TEST(Campaign, ABrokenRecordIsNamedByFileLineAndKey) {
  const fs::path dir = Scratch("broken_record");
  const fs::path scene = SmallScene(dir);
  const std::string run =
      "stress --scene " + scene.string() + " --configs 3 --out " + (dir / "out").string();
  ASSERT_EQ(Traytwin(run, dir).status, 0);
  const fs::path results = dir / "out/results.jsonl";
  std::string text = Slurp(results);
  const size_t second = text.find('\n') + 1;
  const size_t key = text.find("\"succeeded\"", second);
  ASSERT_NE(key, std::string::npos);
  text.replace(key, 11, "\"picked\"");
  std::ofstream(results, std::ios::trunc) << text;
  const std::string where = results.string() + ":2: summary.succeeded: missing";
  for (const std::string& cmd :
       {"report " + (dir / "out").string() + " --no-plots", run,
        "merge " + (dir / "out").string() + " --out " + (dir / "merged").string()}) {
    const CliRun r = Traytwin(cmd, dir);
    EXPECT_EQ(r.status, 2) << cmd;
    EXPECT_THAT(r.err, HasSubstr(where)) << cmd;
  }
}

}  // namespace
}  // namespace traytwin::campaign_test

// Sweeps as a user runs them: every cell of the grid, a comparison's twins on the same trays,
// a target's smallest value, campaigns made before comparisons, and the report's plots.

#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <nlohmann/json.hpp>
#include <regex>
#include <thread>

#include "tests/apps/campaign_helpers.h"
#include "tests/apps/cli_helpers.h"

namespace traytwin::campaign_test {
namespace {

// Writes the sweep file `name` and runs it, which must be refused before anything runs; its
// message.
std::string RefusedSweep(const fs::path& dir, const std::string& name, const std::string& yaml) {
  std::ofstream(dir / name) << yaml;
  const CliRun r =
      Traytwin("sweep " + (dir / name).string() + " --out " + (dir / "bad").string(), dir);
  EXPECT_EQ(r.status, 2) << name;
  EXPECT_FALSE(fs::exists(dir / "bad")) << name;
  return r.err;
}

TEST(Campaign, SweepRunsEveryCellAndRefusesBadKeysBeforeRunning) {
  const fs::path dir = Scratch("sweep");
  SmallScene(dir);
  std::ofstream(dir / "sweep.yaml")
      << "base: small.yaml\nconfigs_per_cell: 2\ngrid:\n"
         "  tray.hole_diameter_mm: [14, 15]\n  tilt.max_deg: [5, 12]\n";
  const CliRun r =
      Traytwin("sweep " + (dir / "sweep.yaml").string() + " --out " + (dir / "out").string(), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(Lines(dir / "out/results.jsonl"), 8);
  const std::string csv = Slurp(dir / "out/summary.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 5);  // header + 4 cells
  EXPECT_NE(csv.find("tray.hole_diameter_mm,tilt.max_deg"), std::string::npos) << csv;
  EXPECT_TRUE(fs::exists(dir / "out/scenes/cell_003.yaml"));

  const std::string bad =
      RefusedSweep(dir, "bad_key.yaml", "base: small.yaml\ngrid:\n  tray.hole_size_mm: [14, 15]\n");
  EXPECT_TRUE(std::regex_search(
      bad, std::regex(R"(bad_key\.yaml:3: tray\.hole_size_mm: is not a scene key)")))
      << bad;
  const std::string impossible =
      RefusedSweep(dir, "bad_value.yaml", "base: small.yaml\ngrid:\n  tilt.max_deg: [5, 40]\n");
  EXPECT_TRUE(std::regex_search(
      impossible,
      std::regex(R"(cell 1 \(tilt\.max_deg = 40\): .*tilt\.max_deg: 40 is impossible)")))
      << impossible;
  const std::string scorer = RefusedSweep(
      dir, "bad_scorer.yaml", "base: small.yaml\nscorer: fancy\ngrid:\n  tilt.max_deg: [5]\n");
  EXPECT_TRUE(std::regex_search(
      scorer,
      std::regex(R"(bad_scorer\.yaml:2: scorer: 'fancy' is not one of: physics, geometric)")))
      << scorer;
}

// A sweep with compare: every cell also runs as a twin with ideal depth, on the same trays: the
// same seeds, holes and settled tilts; the cells' own records are those of the sweep without
// the comparison; a run killed and resumed ends with every configuration once.
TEST(Campaign, CompareRunsEveryCellsTwinOnTheSameTraysAndResumes) {
  const fs::path dir = Scratch("compare");
  SmallScene(dir);
  const std::string sweep =
      "base: small.yaml\nconfigs_per_cell: 10\ngrid:\n  tray.hole_diameter_mm: [14, 15]\n";
  std::ofstream(dir / "plain.yaml") << sweep;
  std::ofstream(dir / "compare.yaml") << sweep << "compare: {camera.depth_model: ideal}\n";
  const std::string run = "sweep " + (dir / "compare.yaml").string() + " --jobs 2 --out ";
  const CliRun r = Traytwin(run + (dir / "full").string(), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  ASSERT_EQ(Traytwin("sweep " + (dir / "plain.yaml").string() + " --jobs 2 --out " +
                         (dir / "plain").string(),
                     dir)
                .status,
            0);
  const auto full = Records(dir / "full/results.jsonl");
  const auto plain = Records(dir / "plain/results.jsonl");
  ASSERT_EQ(full.size(), 40u);  // 2 cells x 10, and their twins
  ASSERT_EQ(plain.size(), 20u);
  for (int config = 0; config < 20; ++config) {
    const nlohmann::json& own = full.at(config);
    const nlohmann::json& twin = full.at(20 + config);
    EXPECT_EQ(own, plain.at(config))
        << "configuration " << config << " changed with the comparison";
    ASSERT_TRUE(twin.contains("summary")) << twin.dump();
    EXPECT_EQ(twin.at("cell"), 2 + config / 10);
    EXPECT_EQ(twin.at("twin_of"), config / 10);
    EXPECT_EQ(twin.at("seed"), own.at("seed"));
    EXPECT_EQ(twin.at("overrides").at("camera.depth_model"), "ideal");
    EXPECT_EQ(twin.at("overrides").at("tray.hole_diameter_mm"),
              own.at("overrides").at("tray.hole_diameter_mm"));
    const auto& a = own.at("parts");
    const auto& b = twin.at("parts");
    ASSERT_EQ(a.size(), b.size()) << "configuration " << config;
    for (size_t k = 0; k < a.size(); ++k) {
      EXPECT_EQ(a[k].at("hole"), b[k].at("hole"));
      EXPECT_NEAR(a[k].at("tilt_deg").get<double>(), b[k].at("tilt_deg").get<double>(), 1e-6)
          << a[k].at("hole");
      EXPECT_GT(b[k].at("points").get<int>(), 0);
    }
  }
  const nlohmann::json manifest = nlohmann::json::parse(Slurp(dir / "full/campaign.json"));
  EXPECT_EQ(manifest.at("compare"), nlohmann::json::parse(R"([["camera.depth_model", "ideal"]])"));
  EXPECT_EQ(manifest.at("cells").at(3).at("twin_of"), 1);
  EXPECT_FALSE(manifest.at("cells").at(1).contains("twin_of"));
  EXPECT_TRUE(fs::exists(dir / "full/scenes/cell_003.yaml"));

  // the report: one row per cell with its twin's figures beside it
  const std::string csv = Slurp(dir / "full/summary.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 3) << csv;  // header + 2 cells, no twin rows
  for (const char* column :
       {",compare_cell,", ",compare_succeeded,", ",compare_success_rate,", ",compare_ci95_lo,",
        ",compare_ci95_hi,", ",compare_no_grasp,", ",compare_difference_points,"}) {
    EXPECT_NE(csv.find(column), std::string::npos) << column << " in " << csv;
  }
  EXPECT_TRUE(std::regex_search(csv, std::regex("\n1,15,10,0,90,\\d+,[0-9.]+,[0-9.]+,[0-9.]+,")))
      << csv;
  const std::string md = Slurp(dir / "full/report.md");
  EXPECT_TRUE(std::regex_search(
      md,
      std::regex(
          R"(\| success \| 95 % interval \| with camera\.depth_model = ideal \| twin - cell \(points\) \|)")))
      << md;
  EXPECT_TRUE(std::regex_search(
      md,
      std::regex(
          R"(\n\| 1 \| 15 \| 10 \| [0-9.]+ % \| [0-9.]+-[0-9.]+ % \| [0-9.]+ % \([0-9.]+-[0-9.]+ %\) \| [-+]?[0-9.]+ \|)")))
      << md;
  EXPECT_EQ(md.find("\n| 2 |"), std::string::npos) << "a twin listed as a cell:\n" << md;
  EXPECT_TRUE(std::regex_search(
      md,
      std::regex(
          R"(## Why parts were not picked\n\n\*\*cell 0 \(tray\.hole_diameter_mm = 14\)\*\*: )")))
      << md;
  EXPECT_TRUE(std::regex_search(
      md,
      std::regex(
          R"(\*with camera\.depth_model = ideal\* \(cell 3\): .*on the same trays it picked \d+ part)")))
      << md;

  // killed with SIGKILL and resumed: every configuration once, as in the uninterrupted run
  const fs::path results = dir / "killed/results.jsonl";
  const std::string bg = "cd " + dir.string() + " && (" + std::string(TRAYTWIN_BINARY) + " " + run +
                         (dir / "killed").string() + " > /dev/null 2>&1 & echo $! > pid)";
  ASSERT_EQ(std::system(bg.c_str()), 0);
  const pid_t pid = std::stoi(Slurp(dir / "pid"));
  for (int wait = 0; wait < 600 && (!fs::exists(results) || Lines(results) < 6); ++wait) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_EQ(::kill(pid, SIGKILL), 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ASSERT_LT(Lines(results), 40) << "the run finished before it could be killed";
  // a twin runs right after its cell's configuration: what a kill leaves holds pairs
  EXPECT_TRUE(Records(results).count(20)) << Slurp(results);
  const CliRun resumed = Traytwin(run + (dir / "killed").string(), dir);
  ASSERT_EQ(resumed.status, 0) << resumed.err;
  EXPECT_EQ(Lines(results), 40);
  EXPECT_EQ(Records(results), full);
}

TEST(Campaign, CompareOverridesAreCheckedLikeACellsWithTheirLine) {
  const fs::path dir = Scratch("compare_bad");
  SmallScene(dir);
  const std::string head = "base: small.yaml\ncells:\n  - {tilt.max_deg: 5}\n";
  const std::string key =
      RefusedSweep(dir, "bad_key.yaml", head + "compare:\n  camera.depth_modl: ideal\n");
  EXPECT_TRUE(std::regex_search(
      key, std::regex(R"(bad_key\.yaml:5: camera\.depth_modl: is not a scene key)")))
      << key;
  const std::string value =
      RefusedSweep(dir, "bad_value.yaml",
                   head + "compare:\n  camera.distance_mm: 1200\n  camera.depth_model: perfect\n");
  EXPECT_TRUE(std::regex_search(
      value,
      std::regex(
          R"(bad_value\.yaml:6: cell 0's twin \(tilt\.max_deg = 5, camera\.distance_mm = 1200, camera\.depth_model = perfect\): camera\.depth_model: 'perfect' is not one of)")))
      << value;
  const std::string impossible =
      RefusedSweep(dir, "impossible.yaml", head + "compare: {tilt.max_deg: 40}\n");
  EXPECT_TRUE(std::regex_search(
      impossible,
      std::regex(
          R"(impossible\.yaml:4: cell 0's twin \(tilt\.max_deg = 40\): tilt\.max_deg: 40 is impossible)")))
      << impossible;
  const std::string not_map = RefusedSweep(dir, "not_map.yaml", head + "compare: ideal\n");
  EXPECT_TRUE(std::regex_search(
      not_map, std::regex(R"(not_map\.yaml:4: compare: a map of scene key to value)")))
      << not_map;
}

// A sweep's target: for each value of the other swept keys, the smallest value of the target's
// key from which on every cell reaches the rate (a smaller one that reaches it with a failing
// one above does not count); none where even the largest falls short. Records made by hand,
// with known rates.
TEST(Campaign, TargetGivesTheSmallestValueFromWhichOnEveryCellReachesTheRate) {
  const fs::path dir = Scratch("target");
  const fs::path scene = SmallScene(dir);
  const fs::path out = dir / "out";
  fs::create_directories(out);
  // hole 14: pitch 18 picks 90 of 100, 20 picks 100, 22 picks 98, 24 picks 100; hole 16: 95, 96,
  // 97, 98
  const std::vector<std::pair<int, int>> cells = {{14, 18}, {14, 20}, {14, 22}, {14, 24},
                                                  {16, 18}, {16, 20}, {16, 22}, {16, 24}};
  const std::vector<int> picked = {90, 100, 98, 100, 95, 96, 97, 98};
  nlohmann::json j_cells = nlohmann::json::array();
  for (const auto& [hole, pitch] : cells) {
    j_cells.push_back(
        {{"overrides", nlohmann::json::array(
                           {nlohmann::json::array({"tray.hole_diameter_mm", std::to_string(hole)}),
                            nlohmann::json::array({"tray.pitch_mm", std::to_string(pitch)})})},
         {"scene", Slurp(scene)},
         {"base_dir", dir.string()}});
  }
  std::ofstream(out / "campaign.json")
      << nlohmann::json{{"kind", "sweep"},
                        {"source", "target.yaml"},
                        {"scorer", "geometric"},
                        {"base_seed", 1},
                        {"configs_per_cell", 1},
                        {"configs", 8},
                        {"swept_keys", {"tray.hole_diameter_mm", "tray.pitch_mm"}},
                        {"cells", j_cells},
                        {"target", {{"key", "tray.pitch_mm"}, {"success", 0.99}}}};
  {
    std::ofstream records(out / "results.jsonl");
    for (size_t i = 0; i < cells.size(); ++i) {
      nlohmann::json parts = nlohmann::json::array();
      for (int k = 0; k < 100; ++k) {
        const bool ok = k < picked[i];
        parts.push_back({{"hole", {k / 10, k % 10}},
                         {"tilt_deg", 1.0},
                         {"perception_status", "ok"},
                         {"grasp_error_mm", 0.2},
                         {"axis_error_deg", 1.0},
                         {"success", ok},
                         {"reason", ok ? "none" : "no_grasp"},
                         {"cycle_time_s", 1.4},
                         {"points", 70}});
      }
      records << nlohmann::json{{"config", i},
                                {"seed", 7},
                                {"cell", i},
                                {"overrides",
                                 {{"tray.hole_diameter_mm", std::to_string(cells[i].first)},
                                  {"tray.pitch_mm", std::to_string(cells[i].second)}}},
                                {"summary",
                                 {{"parts", 100},
                                  {"succeeded", picked[i]},
                                  {"success_rate", picked[i] / 100.0},
                                  {"failures", {{"no_grasp", 100 - picked[i]}}}}},
                                {"parts", parts}}
                     .dump()
              << "\n";
    }
  }
  const CliRun report = Traytwin("report " + out.string() + " --no-plots --gallery 0", dir);
  ASSERT_EQ(report.status, 0) << report.err;
  const std::string md = Slurp(out / "report.md");
  EXPECT_NE(md.find("## Smallest tray.pitch_mm reaching 99 %"), std::string::npos) << md;
  EXPECT_NE(md.find("| tray.hole_diameter_mm = 14 | 24 (100 %, 95 % interval "), std::string::npos)
      << md;
  EXPECT_NE(md.find("| tray.hole_diameter_mm = 16 | none (24: 98 %) |"), std::string::npos) << md;

  // the sweep file's target is checked with its line
  SmallScene(dir);
  const std::string head = "base: small.yaml\ngrid:\n  tray.pitch_mm: [24, 26]\n";
  const std::string unswept =
      RefusedSweep(dir, "unswept.yaml", head + "target: {key: tray.rows, success_percent: 99}\n");
  EXPECT_TRUE(std::regex_search(
      unswept,
      std::regex(R"(unswept\.yaml:4: target\.key: 'tray\.rows' is not one of the swept keys)")))
      << unswept;
  const std::string pct = RefusedSweep(
      dir, "pct.yaml", head + "target:\n  key: tray.pitch_mm\n  success_percent: 120\n");
  EXPECT_TRUE(std::regex_search(
      pct,
      std::regex(
          R"(pct\.yaml:6: target\.success_percent: '120' is out of range; allowed \(0, 100\])")))
      << pct;
  const std::string unknown =
      RefusedSweep(dir, "unknown.yaml", head + "target: {key: tray.pitch_mm, rate: 99}\n");
  EXPECT_TRUE(
      std::regex_search(unknown, std::regex(R"(unknown\.yaml:4: target\.rate: unknown key)")))
      << unknown;
}

// A campaign made before sweeps had comparisons: its campaign.json has neither compare nor
// twin_of, its records no perception reason or depth points. It still reports, replays with
// the seeds it was run with, and a campaign without a comparison is written as it was.
TEST(Campaign, CampaignMadeBeforeComparisonsStillLoads) {
  const fs::path dir = Scratch("old_campaign");
  const fs::path scene = SmallScene(dir);
  const fs::path old = dir / "old";
  fs::create_directories(old);
  std::ofstream(old / "campaign.json") << nlohmann::json{{"kind", "stress"},
                                                         {"source", scene.string()},
                                                         {"scorer", "geometric"},
                                                         {"base_seed", 4},
                                                         {"configs_per_cell", 2},
                                                         {"configs", 2},
                                                         {"swept_keys", nlohmann::json::array()},
                                                         {"cells",
                                                          {{{"overrides", nlohmann::json::array()},
                                                            {"scene", Slurp(scene)},
                                                            {"base_dir", dir.string()}}}}};
  std::ofstream(old / "results.jsonl")
      << R"({"config":0,"seed":1158666845,"cell":0,"overrides":{},"summary":{"parts":2,"succeeded":1,"success_rate":0.5,)"
      << R"("failures":{"no_grasp":1}},"parts":[{"hole":[0,0],"tilt_deg":2.0,"perception_status":"ok","grasp_error_mm":0.2,)"
      << R"("axis_error_deg":1.0,"success":true,"reason":"none","cycle_time_s":1.4},{"hole":[0,1],"tilt_deg":11.0,)"
      << R"("perception_status":"fit too poor","grasp_error_mm":null,"axis_error_deg":null,"success":false,)"
      << R"("reason":"no_grasp","cycle_time_s":null,"detail":"perception: fit too poor: RMS error 0.41 mm, 62 % of the points matched"}]})"
      << "\n";
  const CliRun report = Traytwin("report " + old.string() + " --no-plots --gallery 0", dir);
  ASSERT_EQ(report.status, 0) << report.err;
  const std::string md = Slurp(old / "report.md");
  EXPECT_NE(md.find("- `no_grasp` 1: perception gave no grasp"), std::string::npos) << md;
  EXPECT_NE(md.find("  - fit too poor: 1; most common reason (1 of 1), for example \"RMS error "
                    "0.41 mm, 62 % of the points matched\""),
            std::string::npos)
      << md;
  EXPECT_EQ(Slurp(old / "summary.csv").find("compare_"), std::string::npos);
  // the seeds of configuration i are those it always had
  const CliRun replay = Traytwin("replay " + old.string() + " 1", dir);
  EXPECT_EQ(replay.status, 0) << replay.err;
  EXPECT_NE(replay.out.find("configuration 1: seed 911690200, cell 0\n"), std::string::npos)
      << replay.out;
  // without a comparison, campaign.json is what it was before: an old directory resumes
  ASSERT_EQ(
      Traytwin("stress --scene " + scene.string() + " --configs 2 --out " + (dir / "new").string(),
               dir)
          .status,
      0);
  const nlohmann::json manifest = nlohmann::json::parse(Slurp(dir / "new/campaign.json"));
  EXPECT_FALSE(manifest.contains("compare"));
  EXPECT_FALSE(manifest.at("cells").at(0).contains("twin_of"));
  EXPECT_EQ(Records(dir / "new/results.jsonl").at(0).at("seed"), 1158666845);
}

// scripts/plot_report.py on a list of cells that set different keys (the unset ones empty):
// no heat map (not a grid), the other plots drawn, the twins beside the cells.
TEST(Campaign, PlotScriptDrawsASweepOfCellsThatSetDifferentKeys) {
  if (std::system("/usr/bin/python3 -c 'import matplotlib' > /dev/null 2>&1") != 0) {
    GTEST_SKIP() << "/usr/bin/python3 has no matplotlib (Debian's python3-matplotlib)";
  }
  const fs::path dir = Scratch("plot_cells");
  SmallScene(dir);
  std::ofstream(dir / "cells.yaml")
      << "base: small.yaml\nconfigs_per_cell: 1\ncells:\n"
         "  - {tray.hole_diameter_mm: 15}\n  - {camera.depth_model: ideal, tilt.max_deg: 12}\n"
         "  - {tilt.max_deg: 5, tray.hole_diameter_mm: 14}\n"
         "compare: {camera.depth_model: ideal}\n";
  const CliRun r =
      Traytwin("sweep " + (dir / "cells.yaml").string() + " --out " + (dir / "out").string(), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.err.find("Traceback"), std::string::npos) << r.err;
  const std::string md = Slurp(dir / "out/report.md");
  EXPECT_EQ(md.find("plots were not drawn"), std::string::npos) << md;
  for (const char* png : {"success_by_cell.png", "success_vs_tilt.png", "errors.png"}) {
    EXPECT_TRUE(fs::exists(dir / "out" / png)) << png;
    EXPECT_NE(md.find(std::string("](") + png + ")"), std::string::npos) << png;
  }
  EXPECT_FALSE(fs::exists(dir / "out/heatmap.png"));
  EXPECT_TRUE(std::regex_search(
      r.err,
      std::regex(
          "no heat map: not every cell sets tray\\.hole_diameter_mm and camera\\.depth_model")))
      << r.err;
}

}  // namespace
}  // namespace traytwin::campaign_test

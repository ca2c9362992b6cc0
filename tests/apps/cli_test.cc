// The traytwin command line as a user runs it.

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "common/json_io.h"
#include "io/frame_io.h"
#include "io/ground_truth_io.h"
#include "io/tray_prior_io.h"
#include "perception/frame.h"
#include "perception/ground_truth.h"
#include "perception/tray_prior.h"
#include "tests/apps/cli_helpers.h"

namespace traytwin {
namespace {

namespace fs = std::filesystem;
using cli_test::CliRun;
using cli_test::Scratch;
using cli_test::Slurp;
using cli_test::Traytwin;

TEST(Cli, RenderWritesAFrameThatReadsBack) {
  const fs::path dir = Scratch("render");
  const CliRun r =
      Traytwin("render --scene scenes/default.yaml --out " + (dir / "frame").string(), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(std::regex_search(r.out, std::regex("64 parts in 64 holes; 32 tilted"))) << r.out;
  EXPECT_TRUE(std::regex_search(r.out, std::regex("all parts at rest in their holes"))) << r.out;
  const perception::Frame f = io::ReadFrame((dir / "frame").string());
  EXPECT_EQ(f.rgb.cols, 1280);
  EXPECT_EQ(f.rgb.rows, 720);
  EXPECT_FALSE(f.mask.empty());
  EXPECT_EQ(io::ReadGroundTruth((dir / "frame/gt.json").string()).parts.size(), 64u);
  EXPECT_EQ(io::ReadTrayPrior((dir / "frame/tray.json").string()).holes.size(), 64u);
  EXPECT_TRUE(fs::exists(dir / "frame/scene.yaml"));
  // the saved scene reproduces the frame
  const CliRun again = Traytwin("render --scene " + (dir / "frame/scene.yaml").string() +
                                    " --out " + (dir / "again").string(),
                                dir);
  ASSERT_EQ(again.status, 0) << again.err;
  EXPECT_EQ(Slurp(dir / "frame/depth.png"), Slurp(dir / "again/depth.png"));
}

TEST(Cli, SameSceneAndSeedGiveIdenticalFilesRunAfterRun) {
  const fs::path dir = Scratch("determinism");
  for (const char* name : {"a", "b"}) {
    const CliRun r =
        Traytwin("render --scene scenes/default.yaml --seed 5 --out " + (dir / name).string(), dir);
    ASSERT_EQ(r.status, 0) << r.err;
  }
  for (const char* file :
       {"rgb.png", "depth.png", "mask.png", "gt.json", "camera.json", "tray.json"}) {
    EXPECT_EQ(Slurp(dir / "a" / file), Slurp(dir / "b" / file)) << file;
  }
  const CliRun other =
      Traytwin("render --scene scenes/default.yaml --seed 6 --out " + (dir / "c").string(), dir);
  ASSERT_EQ(other.status, 0) << other.err;
  EXPECT_NE(Slurp(dir / "a/gt.json"), Slurp(dir / "c/gt.json"));
}

TEST(Cli, BadSceneFailsWithTheMessageAndWritesNothing) {
  const fs::path dir = Scratch("bad");
  std::ofstream(dir / "bad.yaml")
      << "seed: 1\ntray:\n  hole_diameter_mm: 14\ntilt:\n  max_deg: 30\n";
  const CliRun r = Traytwin(
      "render --scene " + (dir / "bad.yaml").string() + " --out " + (dir / "frame").string(), dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(std::regex_search(
      r.err, std::regex(R"(^traytwin: error: .*bad\.yaml:5: tilt\.max_deg: 30 is impossible)")))
      << r.err;
  EXPECT_FALSE(fs::exists(dir / "frame"));

  const CliRun missing =
      Traytwin("render --scene nosuch.yaml --out " + (dir / "frame").string(), dir);
  EXPECT_EQ(missing.status, 2);
  EXPECT_TRUE(std::regex_search(missing.err, std::regex(R"(nosuch\.yaml: cannot open the file)")))
      << missing.err;
  EXPECT_FALSE(fs::exists(dir / "frame"));
}

TEST(Cli, PerceiveThenEvalScoreAFrame) {
  const fs::path dir = Scratch("perceive");
  const std::string frame = (dir / "frame").string();
  ASSERT_EQ(Traytwin("render --scene scenes/default.yaml --out " + frame, dir).status, 0);
  const CliRun p = Traytwin("perceive --frame " + frame + " --scene scenes/default.yaml", dir);
  ASSERT_EQ(p.status, 0) << p.err;
  EXPECT_TRUE(std::regex_search(p.out, std::regex(R"(64 holes: .*\d+ ok)"))) << p.out;
  const std::string poses = Slurp(dir / "frame/poses.json");
  EXPECT_NE(poses.find("\"timing_ms\""), std::string::npos);
  EXPECT_EQ(poses.find("NaN"), std::string::npos);
  const CliRun e = Traytwin("eval --frame " + frame + " --poses " + frame + "/poses.json", dir);
  ASSERT_EQ(e.status, 0) << e.err;
  EXPECT_TRUE(
      std::regex_search(e.out, std::regex(R"(grasp point to true axis: median \d\.\d\d mm)")))
      << e.out;
  // BOP19's MSPD through the frame's camera, thresholds 5r..50r px with r = 1280 / 640
  EXPECT_TRUE(std::regex_search(
      e.out,
      std::regex(R"(MSPD: median \d+\.\d\d px, .*BOP AR_MSPD \(10\.0-100\.0 px\): [01]\.\d{3})")))
      << e.out;
  EXPECT_TRUE(fs::exists(dir / "frame/eval.json"));
  // the oracle detector needs the ground truth; a real capture has none
  fs::remove(dir / "frame/gt.json");
  const CliRun o =
      Traytwin("perceive --frame " + frame + " --scene scenes/default.yaml --detector oracle", dir);
  EXPECT_EQ(o.status, 2);
  EXPECT_TRUE(std::regex_search(o.err, std::regex(R"(gt\.json: cannot open the file)"))) << o.err;
  const CliRun missing = Traytwin(
      "perceive --frame " + (dir / "nowhere").string() + " --scene scenes/default.yaml", dir);
  EXPECT_EQ(missing.status, 2);
  EXPECT_TRUE(std::regex_search(missing.err, std::regex(R"(camera\.json: cannot open the file)")))
      << missing.err;
}

// A gripper too weak to hold the part (0.1 N a pad, 0.16 N of friction against 0.18 N of
// weight) on a 3 x 3 tray: a completed run with failures is still exit status 0, and every
// failed pick has its video.
TEST(Cli, RunWritesResultsAndAVideoOfEachFailedPick) {
  const fs::path dir = Scratch("run");
  std::ofstream(dir / "weak.yaml")
      << "seed: 1\ntray:\n  rows: 3\n  cols: 3\ngripper:\n  force_n: 0.1\n";
  const fs::path out = dir / "out";
  const CliRun r =
      Traytwin("run --scene " + (dir / "weak.yaml").string() + " --out " + out.string(), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(std::regex_search(r.out, std::regex(R"(9 parts, 9 picked: \d succeeded)"))) << r.out;
  const nlohmann::json j = nlohmann::json::parse(Slurp(out / "results.json"));
  const nlohmann::json& s = j.at("summary");
  EXPECT_EQ(j.at("scorer"), "physics");
  EXPECT_EQ(s.at("parts"), 9);
  EXPECT_EQ(s.at("attempted"), 9);
  int failed = 0;
  for (const auto& [reason, n] : s.at("failures").items()) failed += n.get<int>();
  EXPECT_EQ(s.at("succeeded").get<int>() + failed, 9);
  EXPECT_GT(failed, 0);
  EXPECT_NEAR(s.at("success_rate").get<double>(), s.at("succeeded").get<double>() / 9, 1e-12);
  ASSERT_EQ(j.at("parts").size(), 9u);
  // a pad may strike a part only where a neighbour picked before it fell back (the weak grip's
  // doing: that neighbour no longer stands where the frame saw it)
  auto after_a_neighbour_fell = [&](const nlohmann::json& p) {
    for (const nlohmann::json& q : j.at("parts")) {
      const bool beside = std::abs(q.at("hole")[0].get<int>() - p.at("hole")[0].get<int>()) <= 1 &&
                          std::abs(q.at("hole")[1].get<int>() - p.at("hole")[1].get<int>()) <= 1;
      const bool fell = q.at("reason") == "slipped" || q.at("reason") == "dropped";
      if (beside && fell && q.at("order").get<int>() < p.at("order").get<int>()) return true;
    }
    return false;
  };
  for (const nlohmann::json& p : j.at("parts")) {
    EXPECT_GT(p.at("cycle_time_s").get<double>(), 0.5);
    EXPECT_LT(p.at("perception").at("grasp_error_mm").get<double>(), 2.0);
    if (p.at("success")) {
      EXPECT_EQ(p.at("reason"), "none");
      continue;
    }
    const bool weak = p.at("reason") == "slipped" || p.at("reason") == "dropped";
    EXPECT_TRUE(weak || (p.at("reason") == "jaw_on_neighbour" && after_a_neighbour_fell(p)))
        << p.at("reason");
    ASSERT_TRUE(p.contains("video")) << p.at("hole");
    EXPECT_TRUE(fs::exists(out / p.at("video").get<std::string>())) << p.at("video");
  }
  for (const char* file :
       {"rgb.png", "depth.png", "mask.png", "camera.json", "gt.json", "poses.json"}) {
    EXPECT_TRUE(fs::exists(out / file)) << file;
  }
}

TEST(Cli, RunIsRepeatableAndRefusesAnUnknownScorer) {
  const fs::path dir = Scratch("run_repeat");
  nlohmann::json parts[2];
  for (int i = 0; i < 2; ++i) {
    const fs::path out = dir / std::to_string(i);
    const CliRun r = Traytwin(
        "run --scene scenes/default.yaml --seed 3 --scorer geometric --out " + out.string(), dir);
    ASSERT_EQ(r.status, 0) << r.err;
    const nlohmann::json j = nlohmann::json::parse(Slurp(out / "results.json"));
    EXPECT_EQ(j.at("scorer"), "geometric");
    EXPECT_EQ(j.at("summary").at("parts"), 64);
    parts[i] = j.at("parts");
  }
  EXPECT_EQ(parts[0], parts[1]);
  const CliRun bad = Traytwin(
      "run --scene scenes/default.yaml --scorer fancy --out " + (dir / "bad").string(), dir);
  EXPECT_EQ(bad.status, 2);
  EXPECT_TRUE(std::regex_search(
      bad.err, std::regex(R"(--scorer: 'fancy' is not one of: physics, geometric)")))
      << bad.err;
  EXPECT_FALSE(fs::exists(dir / "bad"));
}

// The sensor report at one distance: both models measured, the files written, the stereo
// render's IR pair beside its frame; a distance out of range is bad input before any work.
TEST(Cli, SensorReportAndAStereoRender) {
  const fs::path dir = Scratch("sensor_report");
  const CliRun r = Traytwin("sensor-report --scene scenes/default.yaml --distances-mm 1000 --out " +
                                (dir / "report").string(),
                            dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(std::regex_search(
      r.out, std::regex(R"(stereo z 1\.00 m: plane RMS \d+\.\d\d mm \(Intel 1\.55\))")))
      << r.out;
  for (const char* f : {"sensor_report.md", "sensor_report.json", "rms_vs_distance.svg"}) {
    EXPECT_TRUE(fs::exists(dir / "report" / f)) << f;
  }
  EXPECT_NE(Slurp(dir / "report/sensor_report.md").find("| stereo | 1.00 |"), std::string::npos);
  const CliRun bad =
      Traytwin("sensor-report --scene scenes/default.yaml --distances-mm 100 --out " +
                   (dir / "bad").string(),
               dir);
  EXPECT_EQ(bad.status, 2);
  EXPECT_TRUE(std::regex_search(
      bad.err, std::regex(R"(--distances-mm: 100 is outside the allowed range \[200, 5000\])")))
      << bad.err;
  EXPECT_FALSE(fs::exists(dir / "bad"));
  const CliRun st = Traytwin(
      "render --scene scenes/default.yaml --depth-model stereo --out " + (dir / "frame").string(),
      dir);
  ASSERT_EQ(st.status, 0) << st.err;
  EXPECT_TRUE(fs::exists(dir / "frame/ir_left.png"));
  EXPECT_TRUE(fs::exists(dir / "frame/ir_right.png"));
  EXPECT_NE(st.out.find("stereo: renders"), std::string::npos) << st.out;
}

TEST(Cli, SensorReportMeasuresTheModelsAskedForWithTheKeysChanged) {
  const fs::path dir = Scratch("sensor_report_set");
  // a quarter of the samples dropped anywhere: the flat wall keeps three quarters (binomial
  // standard error 0.1 % over its 147 000 pixels)
  const CliRun r = Traytwin(
      "sensor-report --scene scenes/default.yaml --models d415 --set camera.noise.dropout=0.25 "
      "--distances-mm 1000 --bench-only --out " +
          (dir / "report").string(),
      dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(std::regex_search(
      r.out,
      std::regex(R"(d415   z 1\.00 m: plane RMS [0-9.]+ mm \(Intel 1\.55\), fill 7[45]\.\d %)")))
      << r.out;
  EXPECT_EQ(r.out.find("stereo"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("the cell's frame"), std::string::npos) << r.out;  // the bench alone
  EXPECT_EQ(Slurp(dir / "report/sensor_report.json").find("\"stereo\""), std::string::npos);
  const std::string out = " --distances-mm 1000 --out " + (dir / "bad").string();
  const CliRun no_value =
      Traytwin("sensor-report --scene scenes/default.yaml --set camera.noise.dropout" + out, dir);
  EXPECT_EQ(no_value.status, 2);
  EXPECT_NE(no_value.err.find("--set: 'camera.noise.dropout' is not KEY=VALUE"), std::string::npos)
      << no_value.err;
  const CliRun range =
      Traytwin("sensor-report --scene scenes/default.yaml --set camera.noise.dropout=2" + out, dir);
  EXPECT_EQ(range.status, 2);
  EXPECT_TRUE(std::regex_search(range.err, std::regex(R"(camera\.noise\.dropout: 2 .*\[0, 1\])")))
      << range.err;
  const CliRun model =
      Traytwin("sensor-report --scene scenes/default.yaml --models sgm" + out, dir);
  EXPECT_EQ(model.status, 2);
  EXPECT_NE(model.err.find("--models: 'sgm' is not one of: d415, stereo"), std::string::npos)
      << model.err;
  EXPECT_FALSE(fs::exists(dir / "bad"));
}

// scripts/fit_depth_model.py as a user runs it, on one seed and one distance to keep it short;
// a tolerance of 100 % so that its verdict does not decide (the fit's own figures are held by
// FittedD415.ItsStatisticsMatchTheStereoModelsAtThreeDistances)
TEST(Cli, FitDepthModelWritesABlockASceneLoads) {
  const fs::path dir = Scratch("fit_depth_model");
  const std::string cmd = std::string("cd ") + TRAYTWIN_SOURCE_DIR +
                          " && /usr/bin/python3 scripts/fit_depth_model.py" + " --traytwin " +
                          TRAYTWIN_BINARY + " --seeds 1 --distances-mm 1000 --tolerance 1 --out " +
                          (dir / "fit").string() + " > " + (dir / "out.txt").string() + " 2>&1";
  const int raw = std::system(cmd.c_str());
  const std::string out = Slurp(dir / "out.txt");
  ASSERT_TRUE(WIFEXITED(raw) && WEXITSTATUS(raw) == 0) << out;
  // the stereo model's noise correlation is a box window's of 11 px whatever the seed
  EXPECT_NE(out.find("'correlation_px': 11"), std::string::npos) << out;
  EXPECT_NE(out.find("edge_fattening_px"), std::string::npos) << out;
  const std::string block = Slurp(dir / "fit/fitted_noise.yaml");
  ASSERT_NE(block.find("camera:\n  noise:\n    correlation_px: 11\n"), std::string::npos) << block;
  const CliRun scene = Traytwin("scene --scene " + (dir / "fit/fitted_noise.yaml").string(), dir);
  EXPECT_EQ(scene.status, 0) << scene.err;
  EXPECT_TRUE(fs::exists(dir / "fit/fit.json"));
}

TEST(Cli, EverySubcommandHasHelp) {
  const fs::path dir = Scratch("help");
  for (const char* sub : {"render", "export-mjcf", "scene", "perceive", "eval", "run", "stress",
                          "sweep", "merge", "replay", "report"}) {
    const CliRun r = Traytwin(std::string(sub) + " --help", dir);
    EXPECT_EQ(r.status, 0) << sub;
    EXPECT_NE(r.out.find("--"), std::string::npos) << sub;
  }
  EXPECT_NE(Traytwin("", dir).status, 0);  // a subcommand is required
}

TEST(Cli, ExportMjcfAndScene) {
  const fs::path dir = Scratch("mjcf");
  const CliRun r =
      Traytwin("export-mjcf --scene scenes/default.yaml --out " + (dir / "cell.xml").string(), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(Slurp(dir / "cell.xml").find("<mujoco model=\"traytwin\">"), std::string::npos);
  EXPECT_TRUE(std::regex_search(r.out, std::regex(R"(parts: 64 of 64 settled in their holes)")))
      << r.out;
  EXPECT_TRUE(std::regex_search(r.out, std::regex(R"(keyframes: 'settled' .*'park')"))) << r.out;

  const CliRun scene = Traytwin("scene --scene scenes/sparse_tray.yaml", dir);
  ASSERT_EQ(scene.status, 0) << scene.err;
  EXPECT_TRUE(std::regex_search(scene.out, std::regex(R"(fill_fraction: 0\.4)"))) << scene.out;
  const CliRun schema = Traytwin("scene --schema", dir);
  EXPECT_NE(schema.out.find("| `tray.pitch_mm` | 24 | mm |"), std::string::npos) << schema.out;
}

}  // namespace
}  // namespace traytwin

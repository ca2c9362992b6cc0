// The perception pipeline on frames rendered here, for what the committed fixture frame
// (pipeline_fixture_test.cc) cannot show: other seeds, a sparse tray, stereo depth, a far
// camera, few samples, and the same result whatever the thread count.

#include "perception/pipeline.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <memory>
#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>

#include "common/json_io.h"
#include "common/units.h"
#include "io/detection_metrics.h"
#include "io/evaluation.h"
#include "io/poses_io.h"
#include "sim/capture.h"
#include "sim/cell.h"
#include "tests/perception/pipeline_expectations.h"
#include "tests/sim/test_gl.h"
#include "tests/sim/test_scenes.h"

namespace traytwin::perception {

using io::Evaluate;
using io::Evaluation;
using io::PartError;
using io::PosesOf;
using io::WritePoses;
namespace {

// A rendered, settled tray and the perception set up for it.
struct Rendered {
  sim::Scene scene;
  sim::Capture cap;
  PartModel part;
};

Rendered Render(const std::string& scene_file, int seed,
                const std::function<void(sim::Scene*)>& change = {}) {
  sim::test_gl::Shared();
  Rendered r;
  r.scene = sim::LoadScene(sim::test_scenes::SceneFile(scene_file));
  r.scene.seed = seed;
  if (change) change(&r.scene);
  sim::Cell cell(r.scene);
  const sim::SettleReport settle = cell.Settle();
  sim::Renderer renderer(cell.model());
  r.cap = sim::CaptureFrame(cell, renderer, &settle);
  r.part.shape = {cell.layout().part.radius, cell.layout().part.length};
  r.part.mesh = cell.part_geometry().mesh;
  return r;
}

using test_expect::Outcome;

// The sensor's noise, where the options leave it auto, is the scene camera's.
Outcome Perceive(const Rendered& r, PerceptionOptions options) {
  const SensorOptions camera = sim::PerceptionOptionsOf(r.scene).sensor;
  if (!options.sensor.baseline) options.sensor.baseline = camera.baseline;
  if (!options.sensor.subpixel_px) options.sensor.subpixel_px = camera.subpixel_px;
  if (!options.sensor.lateral_px) options.sensor.lateral_px = camera.lateral_px;
  if (!options.sensor.correlation_px) options.sensor.correlation_px = camera.correlation_px;
  if (!options.sensor.window_px) options.sensor.window_px = camera.window_px;
  const Pipeline pipeline(options, r.part, {r.scene.gripper.opening, r.scene.gripper.pad_height},
                          static_cast<uint64_t>(r.scene.seed));
  const auto detector = MakeDetector(options.detector, r.part.shape, r.cap.tray, &r.cap.truth,
                                     static_cast<uint64_t>(r.scene.seed));
  Outcome o;
  o.result = pipeline.Run(r.cap.frame, r.cap.tray, *detector);
  o.eval = Evaluate(PosesOf(o.result, detector->name(), r.part.shape), r.cap.truth,
                    SampleCylinder(r.part.shape.radius, r.part.shape.length, 2000, 1));
  return o;
}

class DefaultTray : public ::testing::TestWithParam<int> {};

TEST_P(DefaultTray, ClassicalDetectorMeetsTheAccuracyTargets) {
  const Rendered r = Render("default.yaml", GetParam());
  test_expect::ExpectAccuracyTargets(Perceive(r, r.scene.perception));
}

TEST_P(DefaultTray, UnionRuleFindsThePartsTheDetectorMisses) {
  const Rendered r = Render("default.yaml", GetParam());
  test_expect::ExpectUnionRuleFindsMissedParts(
      [&](const PerceptionOptions& o) { return Perceive(r, o); }, r.scene.perception);
}

// seed 1 is the fixture frame (pipeline_fixture_test.cc)
INSTANTIATE_TEST_SUITE_P(Seeds, DefaultTray, ::testing::Values(2, 3));

TEST(Pipeline, SameFrameSameResultWhateverTheThreadCount) {
  const Rendered r = Render("default.yaml", 2);
  const int threads = cv::getNumThreads();
  cv::setNumThreads(1);
  const Outcome one = Perceive(r, r.scene.perception);
  cv::setNumThreads(4);
  const Outcome four = Perceive(r, r.scene.perception);
  cv::setNumThreads(threads);
  ASSERT_EQ(one.result.parts.size(), four.result.parts.size());
  for (size_t h = 0; h < one.result.parts.size(); ++h) {
    EXPECT_EQ(one.result.parts[h].status, four.result.parts[h].status);
    EXPECT_EQ(one.result.parts[h].X_WP.matrix(), four.result.parts[h].X_WP.matrix())
        << "hole " << h;
  }
}

TEST(Pipeline, EmptyHolesAreNotReportedAsParts) {
  const Rendered r = Render("sparse_tray.yaml", 3);
  const Outcome o = Perceive(r, r.scene.perception);
  EXPECT_EQ(o.eval.false_found, 0);
  EXPECT_EQ(o.eval.found, o.eval.present);
  int not_found = 0;
  for (const PartResult& p : o.result.parts) not_found += p.status == PartStatus::kNotFound;
  EXPECT_EQ(not_found, 64 - o.eval.present);
}

// Depth from the stereo model: a 9 px matching window over a 9 px part blends the part's
// samples with the tray around it, and the dots the window follows fall differently on each
// part, so the samples within a window share one error. Perception counts the blend's spread
// once per window's worth of samples, and the outline, not the blended depth, tells the lean
// toward or away from the camera (counted per sample, the fits leaned up to 17 deg away from
// the camera and missed the grasp by 5-7 mm). In seed 4 three pairs of parts of neighbouring
// rows touch in the image (seed 5: two): the classical detector splits each pair at the holes'
// axes, so every part is detected on its own. The default pads (8 mm wide, 12 mm tall) hold a
// part whose axis passes within 4.4 mm of their middle (half their width and 8 % of the part's
// radius, as sim/geometric_scorer.cc has it): each pose's grasp error and its axis error over
// the 6 mm from the grasp point to the pads' edge stay within that.
class StereoTray : public ::testing::TestWithParam<int> {};

TEST_P(StereoTray, TouchingPartsAreSplitAndTheLeanComesFromTheOutline) {
  const Rendered r = Render("default.yaml", GetParam(), [](sim::Scene* s) {
    s->camera.depth_model = sim::DepthModel::kStereo;
  });
  const Outcome o = Perceive(r, r.scene.perception);
  EXPECT_EQ(o.eval.detection_tp, 64);
  EXPECT_GE(o.eval.posed, 63) << "of 64";
  EXPECT_EQ(o.eval.false_found, 0);
  // every posed part's axis passes within 4.4 mm of the pads' middle up to their edge
  const double reach = 0.5 * r.scene.gripper.pad_height;
  const double hold = 0.5 * r.scene.gripper.pad_width + 0.08 * r.part.shape.radius;
  for (const PartError& p : o.eval.parts) {
    if (!p.posed) continue;
    EXPECT_LE(p.grasp_error + reach * std::tan(p.axis_error), hold)
        << "hole " << p.hole[0] << "," << p.hole[1] << ": grasp " << p.grasp_error * 1e3
        << " mm, axis " << p.axis_error / kRadPerDeg << " deg";
  }
}

INSTANTIATE_TEST_SUITE_P(Seeds, StereoTray, ::testing::Values(4, 5));

// Seen from a row's end (1.2 m away, 40 deg, azimuth 0) each row's 8 parts touch in the image
// and make one dark component, eight parts' area: split between the holes it covers, each
// piece is a part.
TEST(Pipeline, ARowSeenFromItsEndIsSplitIntoItsParts) {
  const Rendered r = Render("default.yaml", 1, [](sim::Scene* s) {
    s->camera.distance = 1.2;
    s->camera.tilt = 40 * kRadPerDeg;
    s->camera.azimuth = 0;
  });
  const Outcome o = Perceive(r, r.scene.perception);
  EXPECT_GE(o.eval.detection_tp, 60) << "of 64";
  EXPECT_GE(o.eval.posed, 62) << "of 64";
  EXPECT_EQ(o.eval.false_found, 0);
}

// 6 mm pins standing 30 mm out of their holes at 1 m are 5.6 px wide, narrower than the stereo
// matcher's 9 px window: their depth reads as leaning into the tray behind them, and posed by it
// they missed their grasps by 4-9 mm. The outline, fitted better alone, poses them: no more
// than 4 of the parts posed miss by more than a pin's radius (12 and 13 did by depth).
class StereoPins : public ::testing::TestWithParam<int> {};

TEST_P(StereoPins, APinNarrowerThanTheWindowIsPosedByWhatItsOutlineShows) {
  const Rendered r = Render("default.yaml", GetParam(), [](sim::Scene* s) {
    s->camera.depth_model = sim::DepthModel::kStereo;
    s->part.diameter = 0.006;
    s->part.length = 0.040;
    s->tray.hole_diameter = 0.010;
  });
  const Outcome o = Perceive(r, r.scene.perception);
  EXPECT_GE(o.eval.posed, 58) << "of 64";
  EXPECT_EQ(o.eval.false_found, 0);
  int off = 0;
  for (const PartError& p : o.eval.parts) off += p.posed && p.grasp_error > r.part.shape.radius;
  EXPECT_LE(off, 4);
}

INSTANTIATE_TEST_SUITE_P(Seeds, StereoPins, ::testing::Values(1, 2));

// A camera 1.5 m away, the paper's working limit: the depth noise is 3.5 mm, twice the part's
// exposed side is below the fixed thresholds' reach; the cell's own thresholds pose it.
TEST(FarCamera, TheDefaultPartAtOnePointFiveMetresIsPosedWithinTheGraspTarget) {
  const Rendered r = Render("default.yaml", 4, [](sim::Scene* s) { s->camera.distance = 1.5; });
  const Outcome o = Perceive(r, r.scene.perception);
  EXPECT_GE(o.eval.posed, 62) << "of 64";
  EXPECT_EQ(o.eval.false_found, 0);
  EXPECT_LE(o.eval.grasp_error.p95, 2.0e-3);
  PerceptionOptions paper = r.scene.perception;
  paper.thresholds = ThresholdPreset::kPaper;
  paper.segmentation.grouping = GroupingKind::kRegionGrowing;
  // the thresholds alone: the outline does not stand in for the depth the paper's leave
  paper.refine.outline_only = false;
  EXPECT_LT(Perceive(r, paper).eval.posed, 16);
  // poses.json states the thresholds it derived and each pose's uncertainty
  const std::string file =
      (std::filesystem::temp_directory_path() / "traytwin_far_poses.json").string();
  WritePoses(file, o.result, r.cap.tray, "classical", r.part.shape, "");
  const nlohmann::json j = ReadJsonFile(file);
  std::filesystem::remove(file);
  const nlohmann::json& t = j.at("thresholds");
  EXPECT_NEAR(t.at("sigma_z_mm").get<double>(), 3.45, 0.1);  // 1.55 mm x 1.49^2
  EXPECT_NEAR(t.at("surface_clearance_mm").get<double>(),
              3 * o.result.thresholds.sigma_height * 1e3, 1e-9);
  EXPECT_GT(t.at("max_correspondence_mm").get<double>(), 9.0);
  EXPECT_EQ(j.at("sensor").at("subpixel_px").get<double>(), 0.08);
  int with_sigma = 0;
  for (const auto& p : j.at("parts")) {
    if (p.at("status") != "ok") continue;
    const double sigma = p.at("grasp_sigma_mm")[0].get<double>();
    EXPECT_GT(sigma, 0.01);
    EXPECT_LT(sigma, 3.0);
    EXPECT_GE(p.at("grasp_clearance_mm").get<double>(), 3 * sigma);
    ++with_sigma;
  }
  EXPECT_GE(with_sigma, 62);
}

TEST(FarCamera, AHalfFullTrayReportsNoEmptyHoleAsAPart) {
  const Rendered r = Render("default.yaml", 5, [](sim::Scene* s) {
    s->camera.distance = 1.5;
    s->occupancy.fill_fraction = 0.5;
    s->tilt.fraction = 1.0;
  });
  const Outcome o = Perceive(r, r.scene.perception);
  EXPECT_EQ(o.eval.false_found, 0);
  EXPECT_EQ(o.eval.found, o.eval.present);
  EXPECT_EQ(o.eval.present, 32);
}

// 6 mm pins 1.6 m away show 8 to 18 depth samples each: the hole prior (the part's radius and
// length known, its bottom in its hole) and the outline pose them, and each pose states how far
// off it may be. The grasp lies within three standard deviations of its stated uncertainty
// (the radius of its horizontal covariance) for nine in ten of them.
TEST(FewPoints, PosesFromAFewSamplesStayWithinTheirStatedBound) {
  const Rendered r = Render("default.yaml", 1, [](sim::Scene* s) {
    s->part.diameter = 0.006;
    s->part.length = 0.040;
    s->tray.hole_diameter = 0.010;
    s->camera.distance = 1.6;
  });
  const Outcome o = Perceive(r, r.scene.perception);
  int few = 0, within = 0;
  for (const PartResult& p : o.result.parts) {
    if (p.status != PartStatus::kOk || p.points > 25) continue;
    for (const PartError& e : o.eval.parts) {
      if (e.hole != p.hole || !e.posed) continue;
      const Eigen::Vector3d c = p.grasp.closing_W, across = Eigen::Vector3d::UnitZ().cross(c);
      const double bound =
          3 * std::hypot(p.uncertainty.SigmaAlong(c), p.uncertainty.SigmaAlong(across));
      ++few;
      within += e.grasp_error <= bound;
    }
  }
  EXPECT_GE(few, 40);
  EXPECT_GE(within, 0.9 * few) << within << " of " << few;
  EXPECT_EQ(o.eval.false_found, 0);
}

// The classical detector takes the tray's grey level, its noise and the side the parts lie on
// from each frame: bright, dark, coloured and grey parts on light and dark trays, near and far,
// thin pins on a yawed tray seen from the side, a sparse tray, and stereo depth. Each part seen
// at least a quarter is found at IoU 0.5, bar 5 % of them, with no more than 5 % false boxes.
struct DetectorCell {
  const char* name;
  std::function<void(sim::Scene*)> change;
};

void PrintTo(const DetectorCell& cell, std::ostream* os) { *os << cell.name; }

void BrightOnDark(sim::Scene* s) {
  s->part.color = {0.78, 0.79, 0.80};  // machined aluminium
  s->part.specular = 0.6;
  s->tray.color = {0.10, 0.10, 0.11};  // black anodised
}

void ThinPins(sim::Scene* s) {
  s->part.diameter = 0.006;
  s->tray.hole_diameter = 0.010;
}

// Hits and false boxes of a detection at IoU 0.5 against the parts seen at least a quarter.
std::pair<int, int> Score(const Rendered& r, const std::vector<Detection>& found) {
  std::vector<cv::Rect> truth;
  for (const PartTruth& t : r.cap.truth.parts) {
    if (t.visible_fraction >= 0.25) truth.push_back(io::VisibleBox(t));
  }
  int hits = 0;
  for (int m : io::MatchDetections(found, truth)) hits += m >= 0;
  return {hits, static_cast<int>(found.size()) - hits};
}

class ClassicalCells : public ::testing::TestWithParam<DetectorCell> {};

TEST_P(ClassicalCells, FindsThePartsWhateverTheirLook) {
  const Rendered r = Render("default.yaml", 2, GetParam().change);
  const auto detector = MakeClassicalDetector(r.scene.perception.detector.classical, r.part.shape,
                                              r.cap.tray.hole_depth);
  const std::vector<Detection> found = detector->Detect(r.cap.frame, r.cap.tray);
  int seen = 0;
  for (const PartTruth& t : r.cap.truth.parts) seen += t.visible_fraction >= 0.25;
  ASSERT_GT(seen, 0);
  const auto [hits, false_boxes] = Score(r, found);
  EXPECT_GE(hits, 0.95 * seen) << found.size() << " boxes for " << seen << " parts";
  EXPECT_LE(false_boxes, 0.05 * seen);
}

// Without depth the look alone decides, and the polarity with it: told the aluminium parts
// are darker than the black tray, it finds (almost) none of them, and by itself it finds the
// bright parts on the dark tray and the dark parts on the light one.
TEST(ClassicalDetector, WithoutDepthThePolarityTheFrameShowsFindsTheParts) {
  const auto score = [](Rendered r, Polarity polarity) {
    r.cap.frame.depth.setTo(0);
    ClassicalDetectorOptions options = r.scene.perception.detector.classical;
    options.polarity = polarity;
    const auto detector = MakeClassicalDetector(options, r.part.shape, r.cap.tray.hole_depth);
    return Score(r, detector->Detect(r.cap.frame, r.cap.tray));
  };
  const Rendered bright = Render("default.yaml", 3, BrightOnDark);
  EXPECT_LE(score(bright, Polarity::kDark).first, 3) << "of 64";
  const auto [bright_hits, bright_false] = score(bright, Polarity::kAuto);
  EXPECT_GE(bright_hits, 61) << "of 64";
  EXPECT_LE(bright_false, 3);
  const auto [dark_hits, dark_false] = score(Render("default.yaml", 3), Polarity::kAuto);
  EXPECT_GE(dark_hits, 61) << "of 64";
  EXPECT_LE(dark_false, 3);
}

INSTANTIATE_TEST_SUITE_P(
    Looks, ClassicalCells,
    ::testing::Values(DetectorCell{"BrightOnDarkAt1m", BrightOnDark},
                      DetectorCell{"BrightOnDarkAt1p5m",
                                   [](sim::Scene* s) {
                                     BrightOnDark(s);
                                     s->camera.distance = 1.5;
                                   }},
                      DetectorCell{"BrightOnDarkAt0p6mStereo",
                                   [](sim::Scene* s) {
                                     BrightOnDark(s);
                                     s->camera.distance = 0.6;
                                     s->camera.depth_model = sim::DepthModel::kStereo;
                                   }},
                      DetectorCell{"RedOnGrey",
                                   [](sim::Scene* s) {
                                     s->part.color = {0.7, 0.1, 0.1};
                                   }},
                      DetectorCell{"GreyOnGrey",
                                   [](sim::Scene* s) {
                                     s->part.color = {0.55, 0.56, 0.58};
                                     s->part.specular = 0.5;
                                   }},
                      DetectorCell{"ThinPinsYawedTraySideViewAt1p3m",
                                   [](sim::Scene* s) {
                                     ThinPins(s);
                                     s->tray.yaw = 20 * kRadPerDeg;
                                     s->camera.azimuth = 60 * kRadPerDeg;
                                     s->camera.distance = 1.3;
                                   }},
                      DetectorCell{"SparseBrightOnDark",
                                   [](sim::Scene* s) {
                                     BrightOnDark(s);
                                     s->occupancy.fill_fraction = 0.3;
                                   }},
                      DetectorCell{
                          "DarkPinsStereoAt1m",
                          [](sim::Scene* s) { s->camera.depth_model = sim::DepthModel::kStereo; }}),
    [](const ::testing::TestParamInfo<DetectorCell>& info) { return info.param.name; });

}  // namespace
}  // namespace traytwin::perception

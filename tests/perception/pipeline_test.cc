// The perception pipeline on rendered frames of the default cell, with the d415 noise model:
// the accuracy targets, the union rule, empty holes, and frames that lack depth.

#include "perception/pipeline.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <memory>
#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>

#include "common/json_io.h"
#include "common/lean.h"
#include "common/units.h"
#include "io/evaluation.h"
#include "io/poses_io.h"
#include "sim/capture.h"
#include "sim/cell.h"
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

struct Outcome {
  FrameResult result;
  Evaluation eval;
};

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
  const Outcome o = Perceive(r, r.scene.perception);
  const Evaluation& e = o.eval;
  EXPECT_GE(e.posed, 63) << "of 64";
  EXPECT_EQ(e.false_found, 0);
  EXPECT_LE(e.grasp_error.median, 1.0e-3);
  EXPECT_LE(e.grasp_error.p95, 3.0e-3);
  EXPECT_LE(e.axis_error.median, 1.5 * kRadPerDeg);
  EXPECT_GE(e.detection_recall, 0.95);
  EXPECT_GE(e.detection_precision, 0.95);
  for (const PartResult& p : o.result.parts) {
    if (p.status != PartStatus::kOk) continue;
    ASSERT_TRUE(p.X_WP.matrix().allFinite());
    ASSERT_TRUE(p.grasp.p_W.allFinite());
  }
}

TEST_P(DefaultTray, UnionRuleFindsThePartsTheDetectorMisses) {
  const Rendered r = Render("default.yaml", GetParam());
  PerceptionOptions options = r.scene.perception;
  options.detector.kind = DetectorKind::kOracle;
  options.detector.oracle.miss_rate = 0.2;
  const Outcome with_union = Perceive(r, options);
  int missed = 0;
  for (const PartResult& p : with_union.result.parts) missed += !p.detected;
  EXPECT_GE(missed, 6);  // about 13 of 64 boxes dropped
  EXPECT_EQ(with_union.eval.found, 64);
  EXPECT_GE(with_union.eval.posed, 63);
  // without the virtual boxes the missed parts are lost
  options.segmentation.use_virtual_boxes = false;
  const Outcome boxes_only = Perceive(r, options);
  EXPECT_LE(boxes_only.eval.found, 64 - missed);
}

INSTANTIATE_TEST_SUITE_P(Seeds, DefaultTray, ::testing::Values(1, 2, 3));

TEST(Pipeline, EachStepBeyondThePaperPaysItsWay) {
  const Rendered r = Render("default.yaml", 1);
  // the paper's fixed thresholds and region growing, each step added to them in turn
  PerceptionOptions full = r.scene.perception;
  full.thresholds = ThresholdPreset::kPaper;
  full.segmentation.grouping = GroupingKind::kRegionGrowing;
  PerceptionOptions no_outline = full;
  no_outline.refine.silhouette = false;
  PerceptionOptions centred_only = no_outline;
  centred_only.coarse.tray_normal_start = centred_only.coarse.fit_cylinder = false;
  centred_only.icp.hole_prior = centred_only.icp.sensor_weights = false;
  PerceptionOptions paper = centred_only;
  paper.coarse.centre_origin = false;
  const Evaluation e_full = Perceive(r, full).eval;
  const Evaluation e_no_outline = Perceive(r, no_outline).eval;
  const Evaluation e_centred = Perceive(r, centred_only).eval;
  const Evaluation e_paper = Perceive(r, paper).eval;
  // from the centroid, 4 mm in front of the axis, ICP's 2 mm reach poses almost nothing
  EXPECT_LT(e_paper.posed, 16);
  // centred, most fits fail or lean wrongly without the upright start, the weights and the prior
  EXPECT_LT(e_centred.posed, 48);
  EXPECT_GE(e_no_outline.posed, 63);
  // the outline refinement halves the axis error
  EXPECT_GT(e_no_outline.axis_error.median, 1.5 * e_full.axis_error.median);
  EXPECT_GT(e_no_outline.grasp_error.median, 1.5 * e_full.grasp_error.median);
}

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

TEST(Pipeline, MissingDepthGivesAReasonPerPartAndNoPose) {
  Rendered r = Render("default.yaml", 1);
  r.cap.frame.depth.setTo(0);
  const Outcome o = Perceive(r, r.scene.perception);
  for (const PartResult& p : o.result.parts) {
    EXPECT_NE(p.status, PartStatus::kOk);
    if (p.detected) {
      EXPECT_EQ(p.status, PartStatus::kTooFewPoints);
      EXPECT_NE(p.reason.find("depth points"), std::string::npos) << p.reason;
    }
  }
  EXPECT_EQ(o.eval.posed, 0);
  // a band of missing depth across the tray: only the parts in it fail
  Rendered band = Render("default.yaml", 1);
  band.cap.frame.depth(cv::Rect(0, 340, 1280, 40)).setTo(0);
  const Outcome b = Perceive(band, band.scene.perception);
  EXPECT_GT(b.eval.posed, 40);
  EXPECT_LT(b.eval.posed, 64);
  EXPECT_LE(b.eval.grasp_error.p95, 3.0e-3);
}

// A window matcher can draw a small part's samples into the tray around it, so that the depth
// shows the tray where the image shows the part: the outline and the hole then pose it, within
// the uncertainty the pose states and the room the jaws have beside the part.
TEST(Pipeline, APartWhoseDepthShowsOnlyTheTrayIsPosedByItsOutline) {
  Rendered r = Render("default.yaml", 1);
  cv::Mat& depth = r.cap.frame.depth;
  const cv::Mat& mask = r.cap.frame.mask;
  int changed = 0;
  std::vector<std::array<int, 2>> flattened;
  for (const PartTruth& t : r.cap.truth.parts) {
    if (t.tilt_deg > 1 || t.hole[0] < 2 || t.hole[0] > 5 || t.hole[1] < 2 || t.hole[1] > 5)
      continue;
    if (flattened.size() == 3) break;
    // each of its pixels takes the depth of the tray's face 8 px right of the part on its row:
    // past the 2 mm of play to the hole's rim, short of the neighbour's rim 12 mm on
    const int right = t.bbox[2] + 8;
    for (int v = t.bbox[1]; v <= t.bbox[3]; ++v) {
      for (int u = t.bbox[0]; u <= t.bbox[2]; ++u) {
        if (mask.at<uint16_t>(v, u) != t.mask_id) continue;
        depth.at<uint16_t>(v, u) = depth.at<uint16_t>(v, right);
        ++changed;
      }
    }
    flattened.push_back(t.hole);
  }
  ASSERT_EQ(flattened.size(), 3u);
  ASSERT_GT(changed, 150);
  const Outcome o = Perceive(r, r.scene.perception);
  const double jaw_room = 0.5 * (r.scene.gripper.opening - r.scene.part.diameter);
  const double max_lean = MaxLean(0.5 * r.scene.tray.hole_diameter, r.scene.tray.hole_depth,
                                  0.5 * r.scene.part.diameter);
  for (const std::array<int, 2>& hole : flattened) {
    const PartResult* p = nullptr;
    for (const PartResult& q : o.result.parts) p = q.hole == hole ? &q : p;
    ASSERT_NE(p, nullptr);
    ASSERT_EQ(p->status, PartStatus::kOk) << p->reason;
    EXPECT_EQ(p->posed_by, PosedBy::kOutline);
    for (const PartError& e : o.eval.parts) {
      if (e.hole != hole) continue;
      const Eigen::Vector3d c = p->grasp.closing_W, across = Eigen::Vector3d::UnitZ().cross(c);
      const double bound =
          3 * std::hypot(p->uncertainty.SigmaAlong(c), p->uncertainty.SigmaAlong(across));
      EXPECT_LE(e.grasp_error, bound) << hole[0] << "," << hole[1];
      EXPECT_LT(bound, jaw_room);
      // upright told from leaning: within half the lean the hole allows
      EXPECT_LT(e.axis_error, 0.5 * max_lean) << hole[0] << "," << hole[1];
    }
  }
  // without the outline's fallback those parts have too few samples
  PerceptionOptions depth_only = r.scene.perception;
  depth_only.refine.outline_only = false;
  const Outcome d = Perceive(r, depth_only);
  for (const PartResult& q : d.result.parts) {
    for (const std::array<int, 2>& hole : flattened) {
      if (q.hole == hole) {
        EXPECT_NE(q.status, PartStatus::kOk);
      }
    }
  }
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

}  // namespace
}  // namespace traytwin::perception

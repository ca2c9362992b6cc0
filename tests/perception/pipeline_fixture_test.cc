// The perception pipeline on the committed fixture frame of the default cell (d415 noise, seed
// 1; tests/perception/fixture_frame.h), without the simulator: the accuracy targets, the union
// rule, what each step beyond the paper adds, frames that lack depth, and a part whose depth
// shows only the tray. pipeline_test.cc renders the frames these cannot be committed for.

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <opencv2/core.hpp>

#include "common/lean.h"
#include "common/units.h"
#include "io/evaluation.h"
#include "io/poses_io.h"
#include "perception/model_cloud.h"
#include "perception/pipeline.h"
#include "tests/perception/fixture_frame.h"
#include "tests/perception/pipeline_expectations.h"

namespace traytwin::perception {
namespace {

using io::Evaluate;
using io::Evaluation;
using io::PartError;
using io::PosesOf;
using test_fixture::FixtureFrame;
using test_fixture::ReadFixture;

using test_expect::Outcome;

// The sensor's noise, where the options leave it auto, is a D415's: the default scene's camera.
Outcome Perceive(const FixtureFrame& r, const PerceptionOptions& options) {
  const Pipeline pipeline(options, r.part, r.gripper, r.seed);
  const auto detector = MakeDetector(options.detector, r.part.shape, r.tray, &r.truth, r.seed);
  Outcome o;
  o.result = pipeline.Run(r.frame, r.tray, *detector);
  o.eval = Evaluate(PosesOf(o.result, detector->name(), r.part.shape), r.truth,
                    SampleCylinder(r.part.shape.radius, r.part.shape.length, 2000, 1));
  return o;
}

TEST(FixtureFrame, ClassicalDetectorMeetsTheAccuracyTargets) {
  const FixtureFrame r = ReadFixture();
  test_expect::ExpectAccuracyTargets(Perceive(r, PerceptionOptions{}));
}

TEST(FixtureFrame, UnionRuleFindsThePartsTheDetectorMisses) {
  const FixtureFrame r = ReadFixture();
  test_expect::ExpectUnionRuleFindsMissedParts(
      [&](const PerceptionOptions& o) { return Perceive(r, o); }, PerceptionOptions{});
}

TEST(FixtureFrame, EachStepBeyondThePaperPaysItsWay) {
  const FixtureFrame r = ReadFixture();
  // the paper's fixed thresholds and region growing, each step added to them in turn
  PerceptionOptions full;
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

TEST(FixtureFrame, MissingDepthGivesAReasonPerPartAndNoPose) {
  FixtureFrame r = ReadFixture();
  r.frame.depth.setTo(0);
  const Outcome o = Perceive(r, PerceptionOptions{});
  for (const PartResult& p : o.result.parts) {
    EXPECT_NE(p.status, PartStatus::kOk);
    if (p.detected) {
      EXPECT_EQ(p.status, PartStatus::kTooFewPoints);
      EXPECT_NE(p.reason.find("depth points"), std::string::npos) << p.reason;
    }
  }
  EXPECT_EQ(o.eval.posed, 0);
  // a band of missing depth across the tray: only the parts in it fail
  FixtureFrame band = ReadFixture();
  band.frame.depth(cv::Rect(0, 340, 1280, 40)).setTo(0);
  const Outcome b = Perceive(band, PerceptionOptions{});
  EXPECT_GT(b.eval.posed, 40);
  EXPECT_LT(b.eval.posed, 64);
  EXPECT_LE(b.eval.grasp_error.p95, 3.0e-3);
}

// A window matcher can draw a small part's samples into the tray around it, so that the depth
// shows the tray where the image shows the part: the outline and the hole then pose it, within
// the uncertainty the pose states and the room the jaws have beside the part.
TEST(FixtureFrame, APartWhoseDepthShowsOnlyTheTrayIsPosedByItsOutline) {
  FixtureFrame r = ReadFixture();
  cv::Mat& depth = r.frame.depth;
  const cv::Mat& mask = r.frame.mask;
  int changed = 0;
  std::vector<std::array<int, 2>> flattened;
  for (const PartTruth& t : r.truth.parts) {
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
  const Outcome o = Perceive(r, PerceptionOptions{});
  const double jaw_room = 0.5 * (r.gripper.opening - 2 * r.part.shape.radius);
  const double max_lean =
      MaxLean(0.5 * r.tray.hole_diameter, r.tray.hole_depth, 0.5 * 2 * r.part.shape.radius);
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
  PerceptionOptions depth_only;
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

}  // namespace
}  // namespace traytwin::perception

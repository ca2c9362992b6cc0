#pragma once
// What perception must achieve on a full default tray, whether the frame is the committed
// fixture (pipeline_fixture_test.cc) or rendered for another seed (pipeline_test.cc).

#include <gtest/gtest.h>

#include <functional>

#include "common/units.h"
#include "io/evaluation.h"
#include "perception/pipeline.h"

namespace traytwin::perception::test_expect {

struct Outcome {
  FrameResult result;
  io::Evaluation eval;
};
/// Perceives the test's frame with the given options.
using PerceiveFn = std::function<Outcome(const PerceptionOptions&)>;

/// The accuracy targets of the classical detector: 63 of 64 posed, none false, grasp error
/// median 1 mm and p95 3 mm, axis median 1.5 deg, detection recall and precision 0.95; every
/// pose finite.
inline void ExpectAccuracyTargets(const Outcome& o) {
  const io::Evaluation& e = o.eval;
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

/// The union rule: with a fifth of the oracle's boxes dropped, the virtual boxes from the hole
/// array still find every part; without them the missed parts are lost.
inline void ExpectUnionRuleFindsMissedParts(const PerceiveFn& perceive, PerceptionOptions options) {
  options.detector.kind = DetectorKind::kOracle;
  options.detector.oracle.miss_rate = 0.2;
  const Outcome with_union = perceive(options);
  int missed = 0;
  for (const PartResult& p : with_union.result.parts) missed += !p.detected;
  EXPECT_GE(missed, 6);  // about 13 of 64 boxes dropped
  EXPECT_EQ(with_union.eval.found, 64);
  EXPECT_GE(with_union.eval.posed, 63);
  options.segmentation.use_virtual_boxes = false;
  const Outcome boxes_only = perceive(options);
  EXPECT_LE(boxes_only.eval.found, 64 - missed);
}

}  // namespace traytwin::perception::test_expect

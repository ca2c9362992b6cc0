// BOP19's MSSD and MSPD as Evaluate reports them, against values worked out here from the
// definitions (Hodan et al., BOP Challenge 2019; bop_toolkit_lib/pose_error.py): a tiny model,
// hand-built poses and camera, every symmetry and every point, projection written out.

#include "io/pose_errors.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "io/evaluation.h"

namespace traytwin::io {

using perception::CameraInfo;
using perception::GroundTruth;
using perception::ModelCloud;
using perception::PartResult;
using perception::PartStatus;
using perception::PartTruth;
using ::testing::HasSubstr;
using ::testing::Not;
namespace {

// Five points of a part frame, none on the axis but one, at different heights.
ModelCloud TinyModel() {
  ModelCloud m;
  m.points = {{0.004, 0, 0.010},
              {0, 0.003, -0.012},
              {-0.002, -0.001, 0.015},
              {0.001, 0.002, 0},
              {0, 0, -0.015}};
  return m;
}

// A camera 0.5 m above the world origin looking down (z down, x along the world's x), with
// rectangular pixels and an off-centre principal point.
CameraInfo DownCamera(int width) {
  CameraInfo c;
  c.intrinsics = {width,
                  width * 3 / 4,
                  600.0 * width / 640,
                  610.0 * width / 640,
                  0.5 * width + 3.25,
                  0.375 * width - 2.5};
  c.X_WC = Eigen::Translation3d(0.02, -0.01, 0.5) *
           Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()) *
           Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY());
  return c;
}

// A point p (part frame) turned by the k-th of BOP's n = ceil(pi / 0.01) turns about the
// part's z axis, written out: angle 2 pi k / n.
Eigen::Vector3d Turned(const Eigen::Vector3d& p, int k) {
  const int n = static_cast<int>(std::ceil(M_PI / 0.01));
  const double a = 2 * M_PI * k / n, c = std::cos(a), s = std::sin(a);
  return {c * p.x() - s * p.y(), s * p.x() + c * p.y(), p.z()};
}

// u = fx x / z + cx, v = fy y / z + cy of a world point seen by `camera`.
Eigen::Vector2d Pixel(const CameraInfo& camera, const Eigen::Vector3d& p_W) {
  const Eigen::Vector3d p = camera.X_WC.inverse() * p_W;
  const auto& K = camera.intrinsics;
  return {K.fx * p.x() / p.z() + K.cx, K.fy * p.y() / p.z() + K.cy};
}

struct ByDefinition {
  double mssd, mspd;
};

// min over the 315 turns of max over the points: of the 3D distance, and of the pixel distance.
ByDefinition ErrorsByDefinition(const ModelCloud& m, const CameraInfo& camera,
                                const Eigen::Isometry3d& est, const Eigen::Isometry3d& truth) {
  ByDefinition best{INFINITY, INFINITY};
  for (int k = 0; k < 315; ++k) {
    double mssd = 0, mspd = 0;
    for (const Eigen::Vector3d& p : m.points) {
      const Eigen::Vector3d a = est * p, b = truth * Turned(p, k);
      mssd = std::max(mssd, (a - b).norm());
      mspd = std::max(mspd, (Pixel(camera, a) - Pixel(camera, b)).norm());
    }
    best.mssd = std::min(best.mssd, mssd);
    best.mspd = std::min(best.mspd, mspd);
  }
  return best;
}

PartTruth TrueAt(int col, const Eigen::Isometry3d& X) {
  PartTruth t;
  t.hole = {0, col};
  t.X_WP = X;
  t.axis_W = X.linear().col(2);
  t.top_W = X * Eigen::Vector3d(0, 0, 0.015);
  t.bottom_W = X * Eigen::Vector3d(0, 0, -0.015);
  return t;
}

PartResult PosedAt(int col, const Eigen::Isometry3d& X) {
  PartResult r;
  r.hole = {0, col};
  r.found = true;
  r.status = PartStatus::kOk;
  r.X_WP = X;
  r.axis_W = X.linear().col(2);
  r.grasp.p_W = X.translation();
  return r;
}

// Truths leaning in the tray, estimates off by a fraction of a millimetre and degree up to
// several millimetres and degrees, one of them a part turned by half a sampled step.
void HandBuilt(GroundTruth* gt, PosesFile* poses) {
  for (int i = 0; i < 6; ++i) {
    const Eigen::Isometry3d truth =
        Eigen::Translation3d(0.012 * i - 0.03, 0.004 * i, 0.015) *
        Eigen::AngleAxisd(0.05 * i, Eigen::Vector3d(std::cos(i), std::sin(i), 0));
    const double off = 0.25 * (i + 1);  // millimetres and degrees
    const Eigen::Isometry3d est =
        Eigen::Translation3d(1e-3 * off * Eigen::Vector3d(0.6, -0.3, 0.74)) * truth *
        Eigen::AngleAxisd(off * M_PI / 180, Eigen::Vector3d(1, 2, 3).normalized()) *
        Eigen::AngleAxisd((i == 5 ? 0.5 : 7) * 2 * M_PI / 315, Eigen::Vector3d::UnitZ());
    gt->parts.push_back(TrueAt(i, truth));
    poses->parts.push_back(PosedAt(i, est));
  }
}

TEST(BopPoseErrors, MssdAndMspdEqualTheDefinitionsOnHandBuiltPoses) {
  const ModelCloud model = TinyModel();
  for (int width : {640, 1280}) {
    const CameraInfo camera = DownCamera(width);
    GroundTruth gt;
    PosesFile poses;
    HandBuilt(&gt, &poses);
    const Evaluation e = Evaluate(poses, gt, model, &camera);
    ASSERT_TRUE(e.mspd_scored);
    ASSERT_EQ(e.parts.size(), gt.parts.size());
    std::vector<ByDefinition> expected;
    for (size_t i = 0; i < gt.parts.size(); ++i) {
      expected.push_back(ErrorsByDefinition(model, camera, poses.parts[i].X_WP, gt.parts[i].X_WP));
      EXPECT_NEAR(e.parts[i].mssd, expected[i].mssd, 1e-9) << "part " << i;  // 1e-6 mm
      EXPECT_NEAR(e.parts[i].mspd, expected[i].mspd, 1e-6) << "part " << i;  // px
      EXPECT_GT(expected[i].mssd, 1e-5) << "each estimate is off";
    }
    // BOP19's thresholds: MSPD 5r..50r px with r = width / 640, recall over the present parts
    ASSERT_EQ(e.mspd_thresholds.size(), 10u);
    double average = 0;
    for (int k = 1; k <= 10; ++k) {
      const double th = 5.0 * k * width / 640;
      EXPECT_DOUBLE_EQ(e.mspd_thresholds[k - 1], th);
      int below = 0;
      for (const ByDefinition& x : expected) below += x.mspd < th;
      EXPECT_DOUBLE_EQ(e.mspd_recall[k - 1].value_or(-1), below / 6.0) << "threshold " << th;
      average += below / 6.0 / 10;
    }
    EXPECT_NEAR(e.bop_mspd_recall.value_or(-1), average, 1e-12);
    // and MSSD's: 0.05..0.5 of the diameter, after the 1, 2 and 3 mm recalls
    for (int k = 1; k <= 10; ++k) {
      const double th = 0.05 * k * e.diameter;
      int below = 0;
      for (const ByDefinition& x : expected) below += x.mssd < th;
      EXPECT_DOUBLE_EQ(e.mssd_recall[2 + k].value_or(-1), below / 6.0) << "threshold " << th;
    }
  }
}

TEST(BopPoseErrors, AShiftedPointGivesItsDistanceAndItsPixelShift) {
  // one point on the axis, which no symmetry moves: MSSD is the shift, MSPD the pixel shift
  ModelCloud point;
  point.points = {{0, 0, 0.01}};
  CameraInfo camera;
  camera.intrinsics = {640, 480, 600.0, 600.0, 319.5, 239.5};  // the world is the camera frame
  const Eigen::Isometry3d truth(Eigen::Translation3d(0, 0, 0.5));
  const Eigen::Isometry3d est(Eigen::Translation3d(0.001, 0, 0.5));
  GroundTruth gt;
  gt.parts = {TrueAt(0, truth)};
  PosesFile poses;
  poses.parts = {PosedAt(0, est)};
  const Evaluation e = Evaluate(poses, gt, point, &camera);
  EXPECT_NEAR(e.parts[0].mssd, 0.001, 1e-12);
  EXPECT_NEAR(e.parts[0].mspd, 600.0 * 0.001 / 0.51, 1e-9);  // fx * dx / z
  // a sampled turn about the axis of the tiny model is no error at all
  const ModelCloud model = TinyModel();
  poses.parts = {
      PosedAt(0, truth * Eigen::AngleAxisd(40 * 2 * M_PI / 315, Eigen::Vector3d::UnitZ()))};
  const Evaluation turned = Evaluate(poses, gt, model, &camera);
  EXPECT_LT(turned.parts[0].mssd, 1e-12);
  EXPECT_LT(turned.parts[0].mspd, 1e-9);
}

TEST(BopPoseErrors, WithoutACameraMspdIsNullAndBehindItNoPartIsCorrect) {
  const ModelCloud model = TinyModel();
  GroundTruth gt;
  PosesFile poses;
  HandBuilt(&gt, &poses);
  const Evaluation none = Evaluate(poses, gt, model);
  EXPECT_FALSE(none.mspd_scored);
  const nlohmann::json j = EvaluationToJson(none);
  EXPECT_TRUE(j["mspd"].is_null());
  EXPECT_TRUE(j["bop_mspd_recall"].is_null());
  EXPECT_FALSE(j["parts"][0].contains("mspd_px"));
  EXPECT_THAT(EvaluationSummary(none), Not(HasSubstr("MSPD")));

  // the first estimate behind the camera: no MSPD, counted as wrong, null in the JSON
  const CameraInfo camera = DownCamera(640);
  poses.parts[0].X_WP.translation().z() = 0.6;
  const Evaluation e = Evaluate(poses, gt, model, &camera);
  EXPECT_TRUE(std::isinf(e.parts[0].mspd));
  EXPECT_EQ(e.mspd.count, 5);
  EXPECT_LE(e.mspd_recall.back().value_or(-1), 5.0 / 6);
  const nlohmann::json k = EvaluationToJson(e);
  EXPECT_TRUE(k["parts"][0]["mspd_px"].is_null());
  EXPECT_TRUE(k["parts"][1]["mspd_px"].is_number());
  EXPECT_THAT(EvaluationSummary(e), HasSubstr("BOP AR_MSPD (5.0-50.0 px)"));
}

TEST(BopPoseErrors, AxisSymmetriesAreBopsSampling) {
  const std::vector<Eigen::Isometry3d> s = AxisSymmetries();
  ASSERT_EQ(s.size(), 315u);  // ceil(pi / 0.01)
  EXPECT_TRUE(s[0].isApprox(Eigen::Isometry3d::Identity()));
  const Eigen::Vector3d p(0.004, 0.001, 0.01);
  for (int k = 0; k < 315; k += 17) EXPECT_LT((s[k] * p - Turned(p, k)).norm(), 1e-15);
}

}  // namespace
}  // namespace traytwin::io

// BOP19's VSD as io::Vsd and Evaluate give it, against the definition worked out here
// (bop_toolkit_lib/pose_error.vsd, visibility in mode 'bop19'): the model a flat square whose
// distance image this test finds by casting each pixel's ray onto its plane, not by
// rasterising; the frame's depth a background, the true square, an occluder and a hole.

#include "io/vsd.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/errors.h"
#include "io/evaluation.h"

namespace traytwin::io {

using perception::CameraIntrinsics;
namespace {

constexpr double kHalf = 0.010;       // the square's half side, metres
constexpr double kDepthScale = 1e-4;  // metres per depth unit
const double kDiameter = 2 * M_SQRT2 * kHalf;

// Two triangles, counter-clockwise seen from +z, in the part frame's z = 0 plane.
TriangleMesh Square() {
  TriangleMesh m;
  m.vertices = {{-kHalf, -kHalf, 0}, {kHalf, -kHalf, 0}, {kHalf, kHalf, 0}, {-kHalf, kHalf, 0}};
  m.faces = {{0, 1, 2}, {0, 2, 3}};
  return m;
}

CameraIntrinsics SmallCamera() { return {160, 120, 1200.0, 1190.0, 79.3, 61.7}; }

// The distance from the camera centre to the square placed at X_CP along pixel (u, v)'s ray,
// or 0 where the ray misses it: the ray r = ((u - cx) / fx, (v - cy) / fy, 1) meets the plane
// n . (p - t) = 0 at s r with s = (n . t) / (n . r).
double CastRay(const CameraIntrinsics& K, const Eigen::Isometry3d& X_CP, int u, int v) {
  const Eigen::Vector3d r((u - K.cx) / K.fx, (v - K.cy) / K.fy, 1.0);
  const Eigen::Vector3d n = X_CP.linear().col(2), t = X_CP.translation();
  const double s = n.dot(t) / n.dot(r);
  if (s <= 0) return 0;
  const Eigen::Vector3d p_P = X_CP.inverse() * (s * r);
  if (std::abs(p_P.x()) > kHalf || std::abs(p_P.y()) > kHalf) return 0;
  return s * r.norm();
}

// The frame: a background 25 mm behind the true square, the true square itself, a bar in front
// of it by 30 mm over some columns (occluding), and a few pixels without depth.
cv::Mat TestDepth(const CameraIntrinsics& K, const Eigen::Isometry3d& X_true) {
  cv::Mat depth(K.height, K.width, CV_16UC1);
  const double z_true = X_true.translation().z();
  for (int v = 0; v < K.height; ++v) {
    for (int u = 0; u < K.width; ++u) {
      const Eigen::Vector3d r((u - K.cx) / K.fx, (v - K.cy) / K.fy, 1.0);
      double z = z_true + 0.025;
      const double d = CastRay(K, X_true, u, v);
      if (d > 0) z = d / r.norm();
      if (u >= 70 && u < 76) z = z_true - 0.030;
      if (v == 55 && u > 80 && u < 90) z = 0;
      depth.at<uint16_t>(v, u) = static_cast<uint16_t>(std::lround(z / kDepthScale));
    }
  }
  return depth;
}

// pose_error.vsd written out over every pixel of the image.
std::vector<double> VsdByDefinition(const CameraIntrinsics& K, const Eigen::Isometry3d& X_est,
                                    const Eigen::Isometry3d& X_true, const cv::Mat& depth,
                                    const std::vector<double>& taus, double diameter,
                                    long* union_out) {
  long union_count = 0, inter_count = 0;
  std::vector<double> dists;
  for (int v = 0; v < K.height; ++v) {
    for (int u = 0; u < K.width; ++u) {
      const double ray = std::hypot((u - K.cx) / K.fx, (v - K.cy) / K.fy, 1.0);
      const double d = depth.at<uint16_t>(v, u) * kDepthScale * ray;
      const double g = CastRay(K, X_true, u, v), e = CastRay(K, X_est, u, v);
      const bool vis_g = g > 0 && (g - d <= kBopVsdDelta || d == 0);
      const bool vis_e = (e > 0 && (e - d <= kBopVsdDelta || d == 0)) || (vis_g && e > 0);
      union_count += vis_g || vis_e;
      if (vis_g && vis_e) {
        ++inter_count;
        dists.push_back(std::abs(g - e) / diameter);
      }
    }
  }
  *union_out = union_count;
  std::vector<double> errors;
  for (double tau : taus) {
    long cost = union_count - inter_count;
    for (double x : dists) cost += x >= tau;
    errors.push_back(union_count ? static_cast<double>(cost) / union_count : 1.0);
  }
  return errors;
}

std::vector<double> BopTaus() {
  std::vector<double> taus;
  for (int k = 1; k <= 10; ++k) taus.push_back(0.05 * k);
  return taus;
}

Eigen::Isometry3d TrueSquare() {
  return Eigen::Translation3d(0.0012, -0.0008, 0.5) *
         Eigen::AngleAxisd(0.35, Eigen::Vector3d(1, 0.4, 0).normalized());
}

TEST(Vsd, EqualsTheDefinitionByRayCasting) {
  const CameraIntrinsics K = SmallCamera();
  const Eigen::Isometry3d X_true = TrueSquare();
  const cv::Mat depth = TestDepth(K, X_true);
  const std::vector<double> taus = BopTaus();
  // estimates from 1 mm off to 7 mm off along the view and tilted by up to 26 degrees
  for (int i = 0; i < 4; ++i) {
    const Eigen::Isometry3d X_est =
        Eigen::Translation3d(Eigen::Vector3d(0.3, -0.2, 2.0) * 1e-3 * (2 * i + 0.5)) * X_true *
        Eigen::AngleAxisd(0.15 * i, Eigen::Vector3d(0.2, 1, 0).normalized());
    long union_count = 0;
    const std::vector<double> expected =
        VsdByDefinition(K, X_est, X_true, depth, taus, kDiameter, &union_count);
    ASSERT_GT(union_count, 500) << "the square covers a few hundred pixels";
    const std::vector<double> got =
        Vsd(Square(), K, X_est, X_true, depth, kDepthScale, kBopVsdDelta, taus, kDiameter);
    ASSERT_EQ(got.size(), taus.size());
    for (size_t k = 0; k < taus.size(); ++k)
      EXPECT_NEAR(got[k], expected[k], 1e-12) << "estimate " << i << ", tau " << taus[k];
    // the cases are not trivial: some pixels seen in one rendering only, and beyond the closest
    // estimate errors that fall as tau grows
    EXPECT_GT(expected.back(), 0.0) << "estimate " << i;
    EXPECT_LT(expected.back(), 1.0) << "estimate " << i;
    if (i > 0) {
      EXPECT_GT(expected.front(), expected.back()) << "estimate " << i;
    }
  }
}

// An estimate more than delta behind the frame's depth is hidden by it, except where the true
// rendering is visible: there BOP19 keeps it and scores its distance. That shows only where
// tau x diameter exceeds delta, so the diameter here is that of a part 10 cm across.
TEST(Vsd, AnEstimateBehindTheVisibleTruthIsScoredNotHidden) {
  const CameraIntrinsics K = SmallCamera();
  const Eigen::Isometry3d X_true = TrueSquare();
  const cv::Mat depth = TestDepth(K, X_true);
  const std::vector<double> taus = BopTaus();
  const double diameter = 0.100;
  const Eigen::Isometry3d X_est = Eigen::Translation3d(0, 0, 0.020) * X_true;
  long union_count = 0;
  const std::vector<double> expected =
      VsdByDefinition(K, X_est, X_true, depth, taus, diameter, &union_count);
  const std::vector<double> got =
      Vsd(Square(), K, X_est, X_true, depth, kDepthScale, kBopVsdDelta, taus, diameter);
  ASSERT_EQ(got.size(), taus.size());
  for (size_t k = 0; k < taus.size(); ++k)
    EXPECT_NEAR(got[k], expected[k], 1e-12) << "tau " << taus[k];
  // 20 mm is 0.2 of the diameter: wrong at tau 0.05..0.2, right for the most part above
  EXPECT_EQ(got[0], 1.0);
  EXPECT_LT(got.back(), 0.5);
}

TEST(Vsd, TheTruePoseScoresZeroAndAPartBehindTheCameraOne) {
  const CameraIntrinsics K = SmallCamera();
  const Eigen::Isometry3d X_true = TrueSquare();
  const cv::Mat depth = TestDepth(K, X_true);
  for (double e :
       Vsd(Square(), K, X_true, X_true, depth, kDepthScale, kBopVsdDelta, BopTaus(), kDiameter))
    EXPECT_EQ(e, 0.0);
  Eigen::Isometry3d behind = X_true;
  behind.translation().z() = -0.5;
  for (double e :
       Vsd(Square(), K, behind, X_true, depth, kDepthScale, kBopVsdDelta, BopTaus(), kDiameter))
    EXPECT_EQ(e, 1.0);
}

// Evaluate: AR_VSD over the present parts, a part without a pose wrong at every tau and theta.
TEST(Vsd, EvaluateAveragesTheRecallOverTausAndThresholds) {
  perception::CameraInfo camera;
  camera.intrinsics = SmallCamera();
  camera.depth_scale = kDepthScale;  // camera at the world origin, looking along +z
  const Eigen::Isometry3d X_true = TrueSquare();
  const cv::Mat depth = TestDepth(camera.intrinsics, X_true);
  perception::GroundTruth truth;
  PosesFile poses;
  for (int col = 0; col < 2; ++col) {
    perception::PartTruth t;
    t.hole = {0, col};
    t.X_WP = X_true;
    t.axis_W = X_true.linear().col(2);
    t.top_W = t.bottom_W + t.axis_W;
    truth.parts.push_back(t);
    perception::PartResult r;
    r.hole = {0, col};
    r.found = true;
    r.status = col == 0 ? perception::PartStatus::kOk : perception::PartStatus::kTooFewPoints;
    r.X_WP = X_true;
    r.axis_W = t.axis_W;
    poses.parts.push_back(r);
  }
  perception::ModelCloud cloud;
  const TriangleMesh square = Square();
  cloud.points = square.vertices;
  const VsdFrame frame{&depth, &square};
  const Evaluation e = Evaluate(poses, truth, cloud, &camera, &frame);
  ASSERT_TRUE(e.vsd_scored);
  EXPECT_EQ(e.vsd_delta, kBopVsdDelta);
  ASSERT_EQ(e.vsd_recall.size(), 10u);
  for (const Rate& r : e.vsd_recall) EXPECT_DOUBLE_EQ(*r, 0.5);
  EXPECT_DOUBLE_EQ(*e.bop_vsd_recall, 0.5);
  EXPECT_EQ(e.vsd.count, 1);
  EXPECT_EQ(e.vsd.median, 0.0);
  const nlohmann::json j = EvaluationToJson(e);
  EXPECT_DOUBLE_EQ(j["bop_vsd_recall"].get<double>(), 0.5);
  EXPECT_EQ(j["parts"][0]["vsd"].size(), 10u);
  // a depth image of another size is refused, naming it
  const cv::Mat small(10, 10, CV_16UC1, cv::Scalar(0));
  const VsdFrame wrong{&small, &square};
  EXPECT_THROW(Evaluate(poses, truth, cloud, &camera, &wrong), InputError);
}

}  // namespace
}  // namespace traytwin::io

// Unit tests of perception's geometry on analytic clouds: search tree, model sampling, the axis
// and plane fits, ICP, and back-projection.

#include <gtest/gtest.h>

#include <cmath>

#include "common/rng.h"
#include "common/units.h"
#include "perception/camera.h"
#include "perception/icp.h"
#include "perception/kd_tree.h"
#include "perception/model_cloud.h"
#include "perception/sensor_noise.h"
#include "perception/shape_fit.h"
#include "perception/silhouette.h"

namespace traytwin::perception {
namespace {

constexpr double kRadius = 0.005, kLength = 0.030;

// The half of a cylinder's side facing `view` (part frame), with Gaussian noise, in the world
// at X_WP.
std::vector<Eigen::Vector3d> NoisyHalfCylinder(const Eigen::Isometry3d& X_WP,
                                               const Eigen::Vector3d& view, int n, double noise,
                                               Rng& rng) {
  std::vector<Eigen::Vector3d> pts;
  while (static_cast<int>(pts.size()) < n) {
    const double a = rng.Uniform(0, 2 * M_PI);
    const Eigen::Vector3d normal(std::cos(a), std::sin(a), 0);
    if (normal.dot(view) <= 0) continue;
    const Eigen::Vector3d p(kRadius * normal.x(), kRadius * normal.y(),
                            rng.Uniform(-0.5, 0.5) * kLength);
    // braces: the draws in their written order, whatever the compiler (not so for a call's
    // arguments)
    pts.push_back(X_WP * p + noise * Eigen::Vector3d{rng.Normal(), rng.Normal(), rng.Normal()});
  }
  return pts;
}

Eigen::Isometry3d SomePose() {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = (Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(8 * kRadPerDeg, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  X.translation() = Eigen::Vector3d(0.02, -0.01, 0.3);
  return X;
}

TEST(KdTree, NearestMatchesBruteForce) {
  Rng rng(1);
  std::vector<Eigen::Vector3d> pts(2000);
  for (auto& p : pts) p = Eigen::Vector3d{rng.Uniform(), rng.Uniform(), rng.Uniform()};
  const KdTree3 tree(pts);
  for (int q = 0; q < 500; ++q) {
    const Eigen::Vector3d x{rng.Uniform(-0.2, 1.2), rng.Uniform(-0.2, 1.2), rng.Uniform(-0.2, 1.2)};
    int best = 0;
    for (size_t i = 1; i < pts.size(); ++i) {
      if ((pts[i] - x).squaredNorm() < (pts[best] - x).squaredNorm()) best = static_cast<int>(i);
    }
    double d2 = 0;
    EXPECT_EQ(tree.Nearest(x, &d2), best);
    EXPECT_DOUBLE_EQ(d2, (pts[best] - x).squaredNorm());
  }
  double d2 = 0;
  EXPECT_EQ(tree.Nearest(Eigen::Vector3d(5, 5, 5), &d2, 0.01), -1);  // nothing within the limit
}

TEST(ModelCloud, CylinderPointsLieOnTheSurfaceSpreadByArea) {
  const ModelCloud m = SampleCylinder(kRadius, kLength, 20000, 3);
  int on_caps = 0;
  for (size_t i = 0; i < m.points.size(); ++i) {
    const Eigen::Vector3d& p = m.points[i];
    const bool cap = std::fabs(std::fabs(p.z()) - 0.5 * kLength) < 1e-12;
    on_caps += cap;
    if (!cap) {
      ASSERT_NEAR(std::hypot(p.x(), p.y()), kRadius, 1e-12);
    }
    ASSERT_NEAR(m.normals[i].norm(), 1.0, 1e-12);
    ASSERT_GT(m.normals[i].dot(p), 0.0);  // outward
  }
  const double cap_share =
      2 * M_PI * kRadius * kRadius / (2 * M_PI * kRadius * kLength + 2 * M_PI * kRadius * kRadius);
  EXPECT_NEAR(on_caps / 20000.0, cap_share, 4 * std::sqrt(cap_share / 20000));
}

TEST(ShapeFit, AxisFitRecoversAKnownAxisFromANoisyHalfCylinder) {
  Rng rng(5);
  const Eigen::Isometry3d X = SomePose();
  const auto pts = NoisyHalfCylinder(X, Eigen::Vector3d(0, 1, 0), 500, 0.5e-3, rng);
  // the paper's RANSAC line (4 mm) follows the surface: a coarse direction, within ICP's reach.
  // A line leaning more than atan(2 x 4 mm / 30 mm) = 14.9 deg off the axis cannot keep its band
  // on the side at both ends of the part, so it would hold fewer points than one along the axis.
  const double threshold = 0.004;
  const LineFit line = FitLineRansac(pts, threshold, 200, rng);
  ASSERT_TRUE(line.ok);
  const Eigen::Vector3d axis = X.linear().col(2);
  EXPECT_LT(std::acos(std::fabs(line.direction.dot(axis))), std::atan(2 * threshold / kLength));
  // the cylinder of the part's radius through the same points: the axis
  const Eigen::Vector3d towards_viewer = X.linear() * Eigen::Vector3d(0, 1, 0);
  const CylinderAxis fit =
      FitCylinderAxis(pts, kRadius, line.direction, line.point - 0.6 * kRadius * towards_viewer);
  ASSERT_TRUE(fit.ok);
  EXPECT_LT(std::acos(std::fabs(fit.direction.dot(axis))), 0.5 * kRadPerDeg);
  const Eigen::Vector3d off = fit.point - X.translation();
  EXPECT_LT((off - off.dot(axis) * axis).norm(), 0.1e-3);
  EXPECT_NEAR(fit.rms, 0.5e-3, 0.15e-3);  // the noise, across the surface
  // the plane through the seen side, parallel to the axis (2 mm), faces the viewer
  const PlaneFit plane = FitPlaneParallelRansac(pts, line.direction, 0.002, 200, rng);
  ASSERT_TRUE(plane.ok);
  EXPECT_NEAR(plane.normal.dot(line.direction), 0.0, 1e-9);
  EXPECT_GT(std::fabs(plane.normal.dot(X.linear() * Eigen::Vector3d(0, 1, 0))),
            std::cos(20 * kRadPerDeg));
  // the axis of a cylinder of known radius, from the seen side alone
  const Eigen::Vector3d guess =
      line.point - 0.6 * kRadius * (X.linear() * Eigen::Vector3d(0, 1, 0));
  const Eigen::Vector3d on_axis = FitCylinderAxisPoint(pts, axis, kRadius, guess);
  const Eigen::Vector3d r = on_axis - X.translation();
  EXPECT_LT((r - r.dot(axis) * axis).norm(), 0.2e-3);
}

class IcpFromOff : public ::testing::TestWithParam<IcpKind> {};

TEST_P(IcpFromOff, ConvergesFromTenDegreesAndThreeMillimetresOff) {
  Rng rng(9);
  const ModelIndex model(SampleCylinder(kRadius, kLength, 4000, 2));
  const Eigen::Isometry3d X = SomePose();
  // a part seen from one side: its half side and its top, with noise
  auto scene = NoisyHalfCylinder(X, Eigen::Vector3d(0, 1, 0), 300, 0.3e-3, rng);
  for (int i = 0; i < 100; ++i) {
    const double a = rng.Uniform(0, 2 * M_PI), r = kRadius * std::sqrt(rng.Uniform());
    scene.push_back(X * Eigen::Vector3d(r * std::cos(a), r * std::sin(a), 0.5 * kLength) +
                    0.3e-3 * Eigen::Vector3d{rng.Normal(), rng.Normal(), rng.Normal()});
  }
  Eigen::Isometry3d start = X;
  start.linear() =
      Eigen::AngleAxisd(10 * kRadPerDeg, Eigen::Vector3d(1, 1, 0).normalized()) * X.linear();
  start.translation() += Eigen::Vector3d(3e-3, 0, 0);
  IcpRules rules;
  rules.variant = GetParam();
  rules.max_correspondence =
      0.006;  // the start is this far off; the paper's 2 mm assumes a coarse pose
  // about the basin of convergence, not the stop rules: run until the steps vanish
  rules.max_iterations = 200;
  rules.mse_change = 0;
  const IcpResult r = AlignModel(model, scene, start, rules);
  const Eigen::Vector3d axis = X.linear().col(2), got = r.X_WP.linear().col(2);
  EXPECT_LT(std::acos(std::clamp(got.dot(axis), -1.0, 1.0)), 1.0 * kRadPerDeg);
  const Eigen::Vector3d d = r.X_WP.translation() - X.translation();
  EXPECT_LT(d.norm(), 0.5e-3);
  EXPECT_LT(r.rmse, 1e-3);
  EXPECT_GT(r.inlier_fraction, 0.95);
}

INSTANTIATE_TEST_SUITE_P(BothErrors, IcpFromOff,
                         ::testing::Values(IcpKind::kPointToPoint, IcpKind::kPointToPlane));

TEST(Icp, StopsByThePapersRules) {
  Rng rng(4);
  const ModelIndex model(SampleCylinder(kRadius, kLength, 2000, 2));
  const Eigen::Isometry3d X = SomePose();
  const auto scene = NoisyHalfCylinder(X, Eigen::Vector3d(0, 1, 0), 200, 0.3e-3, rng);
  const IcpRules rules;  // the paper's: 20 iterations, 1e-9, 0.1 mm^2, 2 mm
  const IcpResult at_truth = AlignModel(model, scene, X, rules);
  EXPECT_NE(at_truth.stop_rule, IcpStop::kIterations);  // already there: it stops early
  EXPECT_LE(at_truth.iterations, 20);
  Eigen::Isometry3d far = X;
  far.translation() += Eigen::Vector3d(0.05, 0, 0);
  EXPECT_EQ(AlignModel(model, scene, far, rules).stop_rule, IcpStop::kNoCorrespondences);
}

// A stereo matcher's window as wide as a part gives all its samples one error along their lines
// of sight. With that shared spread known, the fit takes the common shift for the samples' and
// the hole prior keeps the part where it stands; without it the part follows its samples.
TEST(Icp, ASharedShiftAlongTheLinesOfSightMovesTheSamplesNotThePart) {
  const ModelIndex model(SampleCylinder(kRadius, kLength, 4000, 2));
  const Eigen::Isometry3d X = SomePose();
  // the camera 1 m away, above the part and on the side its samples face
  const Eigen::Vector3d camera_W = X.translation() + Eigen::Vector3d(0, 0.45, 0.89);
  auto Scene = [&](double shift) {
    Rng rng(13);
    auto scene =
        NoisyHalfCylinder(X, X.linear().transpose() * Eigen::Vector3d(0, 1, 0), 300, 0.3e-3, rng);
    for (int i = 0; i < 100; ++i) {
      const double a = rng.Uniform(0, 2 * M_PI), r = kRadius * std::sqrt(rng.Uniform());
      scene.push_back(X * Eigen::Vector3d(r * std::cos(a), r * std::sin(a), 0.5 * kLength) +
                      0.3e-3 * Eigen::Vector3d{rng.Normal(), rng.Normal(), rng.Normal()});
    }
    return ShiftAlongRays(scene, camera_W, shift);
  };
  IcpAnchor anchor;
  anchor.p_P = Eigen::Vector3d(0, 0, -0.5 * kLength);
  anchor.target_W = X * anchor.p_P;
  anchor.up_W = Eigen::Vector3d::UnitZ();
  IcpSensor sensor;
  sensor.camera_W = camera_W;
  sensor.optical_axis_W = (X.translation() - camera_W).normalized();
  sensor.fx = 1000;
  sensor.noise.subpixel_px = 0.3e-3 * sensor.fx * sensor.noise.baseline;  // 0.3 mm at 1 m, as drawn
  sensor.lateral_sigma_px = 0.3;
  IcpRules rules;
  rules.variant = IcpKind::kPointToPlane;
  rules.max_correspondence = 0.006;
  rules.max_iterations = 100;
  rules.mse_change = 0;
  auto Fit = [&](const std::vector<Eigen::Vector3d>& scene, double shared_sigma) {
    sensor.shared_sigma = shared_sigma;
    return AlignModel(model, scene, X, rules, &anchor, &sensor);
  };
  const double shift = 0.003;
  const IcpResult free_part = Fit(Scene(shift), 0);
  const IcpResult shared = Fit(Scene(shift), 0.005);
  const double moved = (free_part.X_WP.translation() - X.translation()).norm();
  const double held = (shared.X_WP.translation() - X.translation()).norm();
  EXPECT_EQ(free_part.ray_shift, 0.0);
  EXPECT_GT(moved, 1.5e-3);  // the samples pull the part most of their 3 mm
  EXPECT_LT(held, 0.5 * moved);
  EXPECT_NEAR(shared.ray_shift, -shift, 1e-3);  // the fit moves the samples back, toward the camera
  // samples with no shared error: the fit finds none to speak of
  const IcpResult none = Fit(Scene(0), 0.005);
  EXPECT_LT(std::fabs(none.ray_shift), 0.5e-3);
  EXPECT_LT((none.X_WP.translation() - X.translation()).norm(), 0.5e-3);
  // the pose is less certain along the lines of sight once their shift is unknown
  const Eigen::Vector3d ray = sensor.optical_axis_W;
  const double along_free = ray.dot(Fit(Scene(0), 0).covariance.bottomRightCorner<3, 3>() * ray);
  EXPECT_GT(ray.dot(none.covariance.bottomRightCorner<3, 3>() * ray), along_free);
}

TEST(DepthNoise, SharedShareOfABoxWindow) {
  DepthNoise n;
  EXPECT_EQ(n.SharedShare(5), 0.0);  // independent samples share nothing
  n.correlation_px = 11;
  EXPECT_NEAR(n.SharedShare(0), 1.0, 1e-12);       // one pixel: all of it
  EXPECT_NEAR(n.SharedShare(11), 2.0 / 3, 1e-12);  // both forms meet at a = W
  EXPECT_NEAR(n.SharedShare(11 + 1e-9), 2.0 / 3, 1e-9);
  EXPECT_LT(n.SharedShare(100), 0.12);  // a patch much wider than the window: little
}

// Two poses of one part differ by more than the outline's noise past the 3 sigma quantile of a
// chi-square of 6 degrees of freedom, per 2 outline pixels: over 60 pixels of 0.5 px noise,
// against a best pose at 0.5 px RMS, from sqrt(0.25 + 20.06 * 2 * 0.25 / 60) = 0.646 px.
TEST(Outline, APoseIsToldWorseOnlyPastTheOutlinesNoise) {
  EXPECT_FALSE(OutlineFitsWorse(60, 0.5, 0.5, 0.5));
  EXPECT_FALSE(OutlineFitsWorse(60, 0.64, 0.5, 0.5));
  EXPECT_TRUE(OutlineFitsWorse(60, 0.65, 0.5, 0.5));
  // pins posed leaning 8-16 deg away from the camera: 0.74 px and more over ~70 px, 0.55 alone
  EXPECT_TRUE(OutlineFitsWorse(70, 0.74, 0.55, 0.5));
  // a longer outline tells a smaller difference; a fit no worse is never told worse
  EXPECT_TRUE(OutlineFitsWorse(600, 0.55, 0.5, 0.5));
  EXPECT_FALSE(OutlineFitsWorse(600, 0.45, 0.5, 0.5));
  EXPECT_FALSE(OutlineFitsWorse(0, 2.0, 0.5, 0.5));
}

TEST(Camera, BackProjectionRoundTripsAPoint) {
  const CameraIntrinsics k = IntrinsicsFromFovy(1280, 720, 42 * kRadPerDeg);
  EXPECT_NEAR(k.fx, 937.8, 0.05);
  const Eigen::Vector3d p(0.031, -0.047, 0.973);
  const Eigen::Vector2d px = k.Project(p);
  EXPECT_LT((k.BackProject(px.x(), px.y(), p.z()) - p).norm(), 1e-12);
}

}  // namespace
}  // namespace traytwin::perception

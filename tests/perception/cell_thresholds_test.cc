// Thresholds derived from the cell: each against its rule, how they scale with the camera's
// distance, overrides and the paper preset; the noise corrections ICP makes; the hole volumes.

#include "perception/cell_thresholds.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/lean.h"
#include "common/units.h"
#include "perception/hole_volumes.h"
#include "perception/icp.h"

namespace traytwin::perception {
namespace {

// One hole at the world origin (tray top, z up), the default part and hole, a 1280x720 camera
// `distance` above the middle of the part's exposed length looking straight down.
CellModel StraightDown(double distance) {
  CellModel cell;
  cell.camera.intrinsics = IntrinsicsFromFovy(1280, 720, 42 * kRadPerDeg);
  cell.camera.depth_scale = 1e-4;
  cell.tray.rows = cell.tray.cols = 1;
  cell.tray.pitch = 0.024;
  cell.tray.hole_diameter = 0.014;
  cell.tray.hole_depth = 0.015;
  cell.tray.holes = {{{0, 0}, Eigen::Vector3d::Zero()}};
  cell.part = {0.005, 0.030};
  cell.max_lean = MaxLean(0.007, 0.015, 0.005);
  cell.noise = DepthNoise{};
  cell.model_spacing = 5.2e-4;
  // camera z (optical axis) down the world's -z
  cell.camera.X_WC.linear() << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  cell.camera.X_WC.translation() = Eigen::Vector3d(0, 0, 0.0075 + distance);
  return cell;
}

// The Gaussian's share within k sigma and its RMS truncated there, against the density summed
// over a fine grid (the midpoint rule's error is far below the tolerance).
TEST(GaussianNoise, ShareAndTruncatedRmsAreTheDensitysIntegrals) {
  const double sigma = 0.0015;
  for (const double k : {0.25, 0.84, 1.0, 3.0}) {
    const int n = 200000;
    const double limit = k * sigma, dx = 2 * limit / n;
    double mass = 0, second = 0;
    for (int i = 0; i < n; ++i) {
      const double x = -limit + (i + 0.5) * dx;
      const double p =
          std::exp(-0.5 * x * x / (sigma * sigma)) / (sigma * std::sqrt(2 * M_PI)) * dx;
      mass += p;
      second += p * x * x;
    }
    EXPECT_NEAR(ShareWithinSigmas(k), mass, 1e-9) << k;
    EXPECT_NEAR(TruncatedRms(sigma, limit), std::sqrt(second / mass), 1e-9 * sigma) << k;
  }
  // no limit: the whole Gaussian; no sigma: nothing
  EXPECT_NEAR(TruncatedRms(sigma, 1.0), sigma, 1e-12);
  EXPECT_EQ(TruncatedRms(0, 0.001), 0.0);
}

TEST(CellThresholds, EachFollowsItsRule) {
  const CellModel cell = StraightDown(1.0);
  const HoleThresholds t = ResolveHoleThresholds(PerceptionOptions{}, cell, 0);
  const double fx = cell.camera.intrinsics.fx;
  EXPECT_NEAR(t.depth, 1.0, 1e-12);
  EXPECT_NEAR(t.view_cos, 1.0, 1e-12);
  // D415: 1 m^2 x 0.08 px / (938 px x 55 mm) = 1.55 mm, with the 0.1 mm unit's quantisation
  const double sigma = std::hypot(0.08 / (fx * 0.055), 1e-4 / std::sqrt(12.0));
  EXPECT_NEAR(t.sigma_z, sigma, 1e-12);
  EXPECT_NEAR(t.sigma_z, 1.55e-3, 0.01e-3);
  EXPECT_NEAR(t.footprint, 1.0 / fx, 1e-12);
  EXPECT_NEAR(t.sigma_lateral, std::sqrt(0.3 * 0.3 + 1.0 / 12) / fx, 1e-12);
  // looking straight down a tray sample's noise is all height
  EXPECT_NEAR(t.sigma_height, sigma, 1e-12);
  EXPECT_NEAR(t.surface_clearance, 3 * sigma, 1e-12);
  EXPECT_NEAR(t.line_inlier, std::hypot(0.8 * 0.005, 2 * sigma), 1e-12);
  EXPECT_NEAR(t.plane_inlier, std::hypot(0.4 * 0.005, 2 * sigma), 1e-12);
  EXPECT_NEAR(
      t.max_correspondence,
      std::sqrt(std::pow(3 * sigma, 2) + std::pow(3 * t.sigma_lateral, 2) + std::pow(5.2e-4, 2)),
      1e-12);
  EXPECT_NEAR(t.mse_change, std::pow(0.1 / fx, 2), 1e-15);
  EXPECT_NEAR(t.transformation_epsilon, 1e-3 / fx, 1e-15);
  EXPECT_NEAR(t.max_rmse,
              2 * std::sqrt(2.0 / 3 * sigma * sigma + std::pow(t.sigma_lateral, 2) / 3 +
                            std::pow(5.2e-4, 2) / 6),
              1e-12);
  // the bottom: half the 2 mm play, or the lean's lift of the bottom centre (1.3 mm), and noise
  const double vertical = 0.005 * std::sin(cell.max_lean);
  EXPECT_NEAR(t.max_bottom_offset, 3 * std::hypot(std::max(1e-3, vertical), t.sigma_lateral),
              1e-12);
  EXPECT_EQ(t.min_points, kPoseUnknowns + 3);
  // straight down, the part shows its top disc: pi r^2 at 1 m is about 69 pixels
  EXPECT_NEAR(t.expected_points, M_PI * 25e-6 * fx * fx, 0.5);
}

TEST(CellThresholds, NoiseThresholdsGrowWithTheSquareOfTheDistance) {
  const HoleThresholds near = ResolveHoleThresholds(PerceptionOptions{}, StraightDown(1.0), 0);
  const HoleThresholds far = ResolveHoleThresholds(PerceptionOptions{}, StraightDown(1.5), 0);
  EXPECT_NEAR(far.sigma_z / near.sigma_z, 2.25, 0.01);
  EXPECT_NEAR(far.surface_clearance / near.surface_clearance, 2.25, 0.01);
  EXPECT_NEAR(far.footprint / near.footprint, 1.5, 1e-9);
  // at 1.5 m the paper's fixed 2 mm correspondences are a fifth of the noise's reach
  EXPECT_GT(far.max_correspondence, 10e-3);
  EXPECT_LT(far.expected_points, near.expected_points / 2);
}

TEST(CellThresholds, GivenNumbersOverrideAndThePaperPresetIsThePapers) {
  const CellModel cell = StraightDown(1.5);
  PerceptionOptions o;
  o.segmentation.surface_clearance = 0.004;
  o.icp.max_correspondence = 0.006;
  o.segmentation.min_points = 12;
  HoleThresholds t = ResolveHoleThresholds(o, cell, 0);
  EXPECT_EQ(t.surface_clearance, 0.004);
  EXPECT_EQ(t.max_correspondence, 0.006);
  EXPECT_EQ(t.min_points, 12);
  o = PerceptionOptions{};
  o.thresholds = ThresholdPreset::kPaper;
  t = ResolveHoleThresholds(o, cell, 0);
  EXPECT_EQ(t.line_inlier, 0.004);
  EXPECT_EQ(t.plane_inlier, 0.002);
  EXPECT_EQ(t.max_correspondence, 0.002);
  EXPECT_EQ(t.mse_change, 1e-7);
  EXPECT_EQ(t.transformation_epsilon, 1e-9);
  EXPECT_EQ(t.surface_clearance, 0.003);
  EXPECT_EQ(t.min_points, 25);
  EXPECT_EQ(t.min_found_points, 8);
}

TEST(CellThresholds, EmptyHolesStayEmptyAtTheStatedRate) {
  // the smallest n that Poisson noise of mean lambda reaches no more often than the rate
  for (double lambda : {0.05, 0.2, 1.0, 4.0}) {
    const int n = PoissonThreshold(lambda, 1e-4, 1);
    auto at_least = [lambda](int k) {
      double term = std::exp(-lambda), below = 0;
      for (int i = 0; i < k; ++i) {
        below += term;
        term *= lambda / (i + 1);
      }
      return 1 - below;
    };
    EXPECT_LE(at_least(n), 1e-4) << lambda;
    EXPECT_GT(at_least(n - 1), 1e-4) << lambda;
  }
  EXPECT_EQ(PoissonThreshold(0, 1e-4, 3), 3);
  const HoleThresholds t = ResolveHoleThresholds(PerceptionOptions{}, StraightDown(1.0), 0);
  EXPECT_GT(t.false_points, 0);
  EXPECT_EQ(t.min_found_points, PoissonThreshold(t.false_points, kEmptyHoleFalseRate, 3));
}

TEST(CellThresholds, TheSensorIsTheOptionsOrTheFallbackWithTheFramesUnit) {
  SensorOptions o;
  DepthNoise fallback;
  fallback.subpixel_px = 0.1;
  DepthNoise n = ResolveSensor(o, fallback, 1e-3);
  EXPECT_EQ(n.subpixel_px, 0.1);
  EXPECT_EQ(n.depth_unit, 1e-3);
  o.subpixel_px = 0.0;
  n = ResolveSensor(o, fallback, 1e-4);
  EXPECT_EQ(n.subpixel_px, 0.0);
  // no stereo noise: the quantisation alone
  EXPECT_NEAR(n.AxialSigma(1.0, 938), 1e-4 / std::sqrt(12.0), 1e-15);
}

TEST(IcpSensor, ExpectsTheClearancesSelectionAndTheSurfacesCurvature) {
  IcpSensor s;
  s.camera_W = Eigen::Vector3d(0, 0, 1.0);
  s.optical_axis_W = -Eigen::Vector3d::UnitZ();
  s.fx = 938;
  s.clearance = 0.005;
  const double sigma = s.RaySigma(Eigen::Vector3d(0, 0, 0.005));
  // a surface point at the clearance: only samples lifted by the noise were kept, on average
  // sigma sqrt(2 / pi) toward the camera
  const Eigen::Vector3d at =
      s.SelectionShift(Eigen::Vector3d(0, 0, 0.005), Eigen::Vector3d(0, 0, 0.005));
  EXPECT_NEAR(at.z(), sigma * std::sqrt(2 / M_PI), 1e-3 * sigma);
  EXPECT_NEAR(at.head<2>().norm(), 0, 1e-12);
  // far above it, the selection did nothing
  EXPECT_LT(s.SelectionShift(Eigen::Vector3d(0, 0, 0.03), Eigen::Vector3d(0, 0, 0.03)).norm(),
            1e-9);
  // a cylinder's side seen face on, curving across the line of sight: s^2 / (2 R) outward
  const Eigen::Vector3d normal(0, 0, 1), bend(1 / 0.005, 0, 0);
  const double lateral = s.lateral_sigma_px * 0.995 / s.fx;
  const Eigen::Vector3d shift = s.CurvatureShift(Eigen::Vector3d(0, 0, 0.005), normal, bend);
  EXPECT_NEAR(shift.z(), lateral * lateral / (2 * 0.005), 0.01 * lateral * lateral / 0.005);
  EXPECT_NEAR(
      s.CurvatureShift(Eigen::Vector3d(0, 0, 0.005), normal, Eigen::Vector3d::Zero()).norm(), 0, 0);
}

TEST(HoleVolumes, ASampleIsInAVolumeItsNoiseCanPutItIn) {
  const Eigen::Vector2d centre(0, 0);
  const Eigen::Vector3d down = -Eigen::Vector3d::UnitZ();
  // on the axis, 10 mm up: inside by the radius widened with height
  EXPECT_NEAR(VolumeDepth(Eigen::Vector3d(0, 0, 0.01), down, centre, 0.007, 0.25, 0, 0),
              0.007 + 0.0025, 1e-12);
  // 12 mm off the axis, 10 mm up: 2.5 mm outside
  EXPECT_NEAR(VolumeDepth(Eigen::Vector3d(0.012, 0, 0.01), down, centre, 0.007, 0.25, 0, 0),
              -0.0025, 1e-12);
  // seen obliquely, noise along its line of sight can bring it in
  const Eigen::Vector3d oblique = Eigen::Vector3d(-1, 0, -1).normalized();
  EXPECT_LT(VolumeDepth(Eigen::Vector3d(0.012, 0, 0.01), oblique, centre, 0.007, 0.25, 0.001, 0),
            0);
  EXPECT_GT(VolumeDepth(Eigen::Vector3d(0.012, 0, 0.01), oblique, centre, 0.007, 0.25, 0.006, 0),
            0);
  // sideways noise counts in full
  EXPECT_NEAR(VolumeDepth(Eigen::Vector3d(0.012, 0, 0.01), down, centre, 0.007, 0.25, 0, 0.003),
              0.0005, 1e-12);
}

}  // namespace
}  // namespace traytwin::perception

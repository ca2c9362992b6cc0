// What a window matcher makes of a small part's depth, as perception predicts it: a part about
// as wide as the window reads drawn toward the tray, a step the matcher resolves does not, and
// the offsets move a sample back onto the surface its pixel sees.

#include "perception/window_blend.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/units.h"

namespace traytwin::perception {
namespace {

// A D415-like camera `distance` above the tray's top (z = 0), looking straight down, and a
// 10 mm x 30 mm pin standing in a 14 mm x 15 mm hole under the image centre.
struct Cell {
  explicit Cell(double distance, int window) {
    camera.intrinsics = IntrinsicsFromFovy(1280, 720, 42 * kRadPerDeg);
    camera.intrinsics.cx = 640;
    camera.intrinsics.cy = 360;
    camera.X_WC.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
    camera.X_WC.translation() = Eigen::Vector3d(0, 0, distance);
    scene.camera = &camera;
    scene.hole_radius = 0.007;
    scene.hole_depth = 0.015;
    scene.part = {0.005, 0.030};
    scene.window_px = window;
    // the pin's centre on the tray's top: its bottom on the hole's floor, its top 15 mm up
    X_WP.translation() = Eigen::Vector3d::Zero();
  }
  double Fb() const { return camera.intrinsics.fx * scene.baseline; }
  CameraInfo camera;
  BlendScene scene;
  Eigen::Isometry3d X_WP = Eigen::Isometry3d::Identity();
};

TEST(WindowBlend, APartAsWideAsTheWindowReadsDrawnTowardTheTray) {
  const Cell cell(1.0, 9);
  const WindowBlend blend(cell.scene);
  double surface = 0, blended = 0;
  blend.DepthAt(cell.X_WP, 640, 360, &surface, &blended);
  // the centre pixel sees the pin's top, 15 mm above the tray
  EXPECT_NEAR(surface, 0.985, 1e-9);
  // the pin's top is 9.4 px across at 1 m: 69 of the window's 81 pixels (85 %) see it, the rest
  // the gap (the hole's floor, 15 mm below the top) or the tray; the blend lies between the
  // shares 0.8 over the floor and 0.9 over the tray
  const double fb = cell.Fb();
  const double d_part = fb / 0.985, d_tray = fb / 1.0, d_floor = fb / 1.015;
  const double deepest = fb / (0.8 * d_part + 0.2 * d_floor);
  const double nearest = fb / (0.9 * d_part + 0.1 * d_tray);
  EXPECT_GT(blended, nearest);
  EXPECT_LT(blended, deepest);
  // beside the pin the window holds less of it: its samples read deeper still
  double edge_surface = 0, edge_blended = 0;
  blend.DepthAt(cell.X_WP, 643, 360, &edge_surface, &edge_blended);
  EXPECT_NEAR(edge_surface, 0.985, 1e-9);
  EXPECT_GT(edge_blended - edge_surface, blended - surface);
}

TEST(WindowBlend, AStepTheMatcherResolvesIsNotBlended) {
  // at 0.4 m the pin's top (12.2 px in radius) stands 9.7 px of disparity above the hole's
  // floor: near its rim the window holds two surfaces to the matcher, which takes the centre's
  const Cell cell(0.4, 9);
  const WindowBlend blend(cell.scene);
  double surface = 0, blended = 0;
  blend.DepthAt(cell.X_WP, 651, 360, &surface, &blended);
  EXPECT_NEAR(surface, 0.385, 1e-9);
  EXPECT_DOUBLE_EQ(blended, surface);
  // the same pixel at 1 m (where it sees the gap's floor) is blended with the pin beside it
  const Cell far(1.0, 9);
  const WindowBlend far_blend(far.scene);
  far_blend.DepthAt(far.X_WP, 645, 360, &surface, &blended);
  EXPECT_NEAR(surface, 1.015, 1e-9);
  EXPECT_LT(blended, surface - 1e-3);
}

TEST(WindowBlend, OffsetsMoveASampleBackOntoTheSurfaceItsPixelSees) {
  const Cell cell(1.0, 9);
  const WindowBlend blend(cell.scene);
  double surface = 0, blended = 0;
  blend.DepthAt(cell.X_WP, 642, 361, &surface, &blended);
  // the sample as the matcher reads it: on its pixel's line of sight, at the blended depth
  const CameraIntrinsics& K = cell.camera.intrinsics;
  const Eigen::Vector3d sample_W = cell.camera.X_WC * K.BackProject(642, 361, blended);
  std::vector<Eigen::Vector3d> offsets;
  blend.Offsets(cell.X_WP, {sample_W}, &offsets);
  ASSERT_EQ(offsets.size(), 1u);
  const Eigen::Vector3d on_surface = sample_W - offsets[0];
  EXPECT_NEAR((cell.camera.X_WC.inverse() * on_surface).z(), surface, 1e-9);
  // the pin's top is at z = 15 mm
  EXPECT_NEAR(on_surface.z(), 0.015, 1e-9);
  // without a window nothing moves
  Cell plain(1.0, 1);
  const WindowBlend none(plain.scene);
  none.Offsets(plain.X_WP, {sample_W}, &offsets);
  EXPECT_EQ(offsets[0], Eigen::Vector3d::Zero());
}

TEST(WindowBlend, SamplesOffThePartOrBehindTheCameraAreLeftAlone) {
  const Cell cell(1.0, 9);
  const WindowBlend blend(cell.scene);
  std::vector<Eigen::Vector3d> offsets;
  // far from the part (the tray's plain face, its window all one plane) and behind the camera
  blend.Offsets(cell.X_WP, {Eigen::Vector3d(0.2, 0.1, 0.0), Eigen::Vector3d(0, 0, 2.0)}, &offsets);
  ASSERT_EQ(offsets.size(), 2u);
  EXPECT_EQ(offsets[0], Eigen::Vector3d::Zero());
  EXPECT_EQ(offsets[1], Eigen::Vector3d::Zero());
}

}  // namespace
}  // namespace traytwin::perception

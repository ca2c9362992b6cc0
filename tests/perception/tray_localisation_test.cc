// Tray localisation on frames rendered here, for the cells the committed fixture frame
// (tray_localisation_fixture_test.cc) cannot give: the outline fixes offsets beyond half a
// pitch, stereo depth 1.6 m away still places the grid, and a calibration trusted exactly is
// still found.

#include "perception/tray_localisation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>

#include "common/units.h"
#include "sim/capture.h"
#include "sim/cell.h"
#include "sim/depth_sensor.h"
#include "tests/perception/tray_pose_error.h"
#include "tests/sim/test_gl.h"
#include "tests/sim/test_scenes.h"

namespace traytwin::perception {
namespace {

using test_fixture::PoseError;

// A settled, rendered cell and the depth noise perception assumes for its camera.
struct Rendered {
  sim::Scene scene;
  DepthNoise noise;
  sim::Capture cap;
};

Rendered Render(const std::function<void(sim::Scene*)>& edit) {
  sim::test_gl::Shared();
  Rendered r;
  r.scene = sim::LoadScene(sim::test_scenes::SceneFile("default.yaml"));
  edit(&r.scene);
  sim::Cell cell(r.scene);
  const sim::SettleReport settle = cell.Settle();
  sim::Renderer renderer(cell.model());
  r.cap = sim::CaptureFrame(cell, renderer, &settle);
  r.noise = sim::PerceivedDepthNoise(r.scene.camera);
  return r;
}

PoseError ErrorOf(const Rendered& r, const Eigen::Isometry3d& X_WT) {
  return test_fixture::ErrorOf(r.cap.frame, r.cap.truth, X_WT);
}

TEST(TrayLocalisation, OutlineFixesAnOffsetBeyondHalfAPitch) {
  // the camera turned 1 deg (the most the defaults allow): every hole 15-20 mm off, more than
  // half the 24 mm pitch, so the hole grid alone would be placed one hole off
  const Rendered r = Render([](sim::Scene* s) {
    s->seed = 3;
    s->calibration.camera_rotation_error = 1.0 * kRadPerDeg;
  });
  const Eigen::Isometry3d X_CT_given = r.cap.frame.camera.X_WC.inverse() * r.cap.tray.X_WT;
  const Eigen::Isometry3d X_CT_true = r.cap.truth.X_WC.inverse() * r.cap.truth.X_WT;
  const Eigen::Vector3d off_T = X_CT_true.inverse() * X_CT_given.translation();
  ASSERT_GT(off_T.head<2>().norm(), 0.5 * r.scene.tray.pitch);
  const TrayLocalisation found = LocaliseTray(r.cap.frame, r.cap.tray, r.noise);
  ASSERT_TRUE(found.ok) << found.reason;
  const PoseError e = ErrorOf(r, found.X_WT);
  EXPECT_LE(e.translation, 0.3e-3);
  EXPECT_LE(e.angle, 0.05 * kRadPerDeg);
}

// Stereo depth 1.6 m away: the 9 px matching window draws each 6 px part into the tray around
// it, so that what stands in the holes reads near the face's height, and on these trays the
// holes' pattern alone put the grid half a pitch off (the outline then could not tell which
// multiple of the pitch it lay at). The parts standing above the face count as what the holes
// hold, and the outline chooses between the phase and the one half a pitch over.
TEST(TrayLocalisation, StereoDepthAtOnePointSixMetresStillPlacesTheGrid) {
  for (int seed : {2107036044, 576955452}) {
    const Rendered r = Render([&](sim::Scene* s) {
      s->seed = seed;
      s->camera.distance = 1.6;
      s->camera.depth_model = sim::DepthModel::kStereo;
    });
    const TrayLocalisation found = LocaliseTray(r.cap.frame, r.cap.tray, r.noise);
    ASSERT_TRUE(found.ok) << "seed " << seed << ": " << found.reason;
    const PoseError e = ErrorOf(r, found.X_WT);
    std::printf("seed %d: %.2f mm, %.3f deg\n", seed, e.translation * 1e3, e.angle / kRadPerDeg);
    // every hole, the farthest from the centre turned by the angle, placed within the play a
    // part has in its hole (2 mm each side)
    const double corner = std::sqrt(2.0) * 0.5 * (r.scene.tray.cols - 1) * r.scene.tray.pitch;
    const double play = 0.5 * (r.scene.tray.hole_diameter - r.scene.part.diameter);
    EXPECT_LE(e.translation + e.angle * corner, play) << "seed " << seed;
  }
}

// A calibration trusted exactly (no position or rotation searched) still finds the tray: the
// search covers at least what the sensor's noise leaves unknown.
TEST(TrayLocalisation, ACalibrationTrustedExactlyIsNotSearchedAndStillFound) {
  const Rendered r = Render([](sim::Scene* s) {
    s->seed = 4;
    s->calibration.camera_position_error = s->calibration.tray_position_error = 0;
    s->calibration.camera_rotation_error = s->calibration.tray_rotation_error = 0;
  });
  TrayLocalisationOptions trusted;
  trusted.max_position_error = trusted.max_rotation_error = 0;
  const TrayLocalisation found = LocaliseTray(r.cap.frame, r.cap.tray, r.noise, trusted);
  ASSERT_TRUE(found.ok) << found.reason;
  const PoseError e = ErrorOf(r, found.X_WT);
  EXPECT_LE(e.translation, 0.3e-3);
  EXPECT_LE(e.angle, 0.05 * kRadPerDeg);
}

}  // namespace
}  // namespace traytwin::perception

#include <gtest/gtest.h>

#include <cmath>

#include "common/units.h"
#include "sim/capture.h"
#include "sim/layout.h"
#include "sim/scene.h"

namespace traytwin::sim {
namespace {

double Angle(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle();
}

TEST(Calibration, ErrorsMoveTheBelievedPosesByExactlyTheSetAmountsAndTheTrayRigidly) {
  Scene scene;
  const Layout layout = BuildLayout(scene, {0.005, 0.030});
  const perception::TrayPrior truth = TrayPriorOf(scene, layout);
  const Eigen::Isometry3d X_WC = CameraPose(scene.camera, layout.X_WT);

  // no error: what perception is given is the truth
  Eigen::Isometry3d camera = X_WC;
  perception::TrayPrior tray = truth;
  ApplyCalibrationError(scene, &camera, &tray);
  EXPECT_TRUE(camera.isApprox(X_WC, 1e-15));
  EXPECT_TRUE(tray.X_WT.isApprox(truth.X_WT, 1e-15));

  scene.calibration.camera_position_error = 0.002;
  scene.calibration.camera_rotation_error = 0.5 * kRadPerDeg;
  scene.calibration.tray_position_error = 0.001;
  scene.calibration.tray_rotation_error = 0.2 * kRadPerDeg;
  std::vector<Eigen::Vector3d> moves;
  for (int seed : {1, 2, 3}) {
    scene.seed = seed;
    camera = X_WC;
    tray = truth;
    ApplyCalibrationError(scene, &camera, &tray);
    EXPECT_NEAR((camera.translation() - X_WC.translation()).norm(), 0.002, 1e-12);
    EXPECT_NEAR(Angle(camera.linear(), X_WC.linear()), 0.5 * kRadPerDeg, 1e-12);
    EXPECT_NEAR((tray.X_WT.translation() - truth.X_WT.translation()).norm(), 0.001, 1e-12);
    EXPECT_NEAR(Angle(tray.X_WT.linear(), truth.X_WT.linear()), 0.2 * kRadPerDeg, 1e-12);
    // the hole array moves as one body with the tray frame
    for (size_t h = 0; h < truth.holes.size(); ++h) {
      const Eigen::Vector3d in_tray = truth.X_WT.inverse() * truth.holes[h].p_W;
      EXPECT_LT((tray.X_WT * in_tray - tray.holes[h].p_W).norm(), 1e-12);
    }
    moves.push_back(camera.translation() - X_WC.translation());
  }
  // each seed its own direction
  EXPECT_GT((moves[0] - moves[1]).norm(), 1e-4);
  EXPECT_GT((moves[1] - moves[2]).norm(), 1e-4);
}

}  // namespace
}  // namespace traytwin::sim

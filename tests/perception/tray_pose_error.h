#pragma once
// How far a tray pose perception gives lies from the truth, in the frame perception sees it
// from: the tray relative to the camera.

#include <Eigen/Geometry>

#include "perception/frame.h"
#include "perception/ground_truth.h"

namespace traytwin::perception::test_fixture {

struct PoseError {
  double translation = 0, angle = 0;
};

/// The tray relative to the camera, as found (or as given) at `X_WT` with the frame's camera,
/// against the truth's: the error of the tray frame's origin and the angle between the two.
inline PoseError ErrorOf(const Frame& frame, const GroundTruth& truth,
                         const Eigen::Isometry3d& X_WT) {
  const Eigen::Isometry3d X_CT = frame.camera.X_WC.inverse() * X_WT;
  const Eigen::Isometry3d X_CT_true = truth.X_WC.inverse() * truth.X_WT;
  const Eigen::Isometry3d E = X_CT_true.inverse() * X_CT;
  return {E.translation().norm(), Eigen::AngleAxisd(E.linear()).angle()};
}

}  // namespace traytwin::perception::test_fixture

#pragma once
/// BOP19's symmetry-aware pose errors (Hodan et al., "BOP Challenge 2019"; the reference is the
/// BOP toolkit's bop_toolkit_lib/pose_error.py and misc.get_symmetry_transformations):
///  - MSSD, the Maximum Symmetry-aware Surface Distance: over the model points, the largest
///    distance between a point placed by the estimated pose and by the true pose composed with
///    a symmetry, minimised over the symmetries;
///  - MSPD, the Maximum Symmetry-aware Projection Distance: the same with the points' 2D
///    projections under the camera's intrinsics, in pixels.

#include <Eigen/Geometry>
#include <vector>

#include "perception/camera.h"

namespace traytwin::io {

/// BOP's bound on how finely a continuous symmetry is sampled (max_sym_disc_step): the model
/// point furthest from the axis moves at most this fraction of the diameter between samples.
inline constexpr double kBopMaxSymmetryStep = 0.01;

/// The symmetries of a part symmetric about its z axis through the part frame's origin, as BOP
/// samples a continuous symmetry: ceil(pi / kBopMaxSymmetryStep) = 315 turns 2 pi / 315 apart,
/// the first the identity. Each maps the part frame onto itself.
std::vector<Eigen::Isometry3d> AxisSymmetries();

/// MSSD in metres: `points` in the part frame, `X_est` and `X_true` the part in any one frame,
/// `symmetries` in the part frame (the identity among them for a part with none). Exact: every
/// point and every symmetry count. Precondition: neither list is empty.
double Mssd(const std::vector<Eigen::Vector3d>& points, const Eigen::Isometry3d& X_est,
            const Eigen::Isometry3d& X_true, const std::vector<Eigen::Isometry3d>& symmetries);

/// MSPD in pixels: as Mssd, with the poses the part in the camera C (OpenCV axes) and the
/// distances between the points' projections under `K` (pixel centres at integers, no lens
/// distortion). Precondition: every point in front of the camera (z > 0) in both poses.
double Mspd(const std::vector<Eigen::Vector3d>& points, const perception::CameraIntrinsics& K,
            const Eigen::Isometry3d& X_CP_est, const Eigen::Isometry3d& X_CP_true,
            const std::vector<Eigen::Isometry3d>& symmetries);

}  // namespace traytwin::io

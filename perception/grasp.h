#pragma once
/// The grasp of one part from its estimated pose: a point on the axis below the top, the
/// parallel gripper's closing direction and the wrist yaw, and whether the part's section fits
/// between the open jaws there.

#include <string>

#include <Eigen/Geometry>

#include "perception/coarse_pose.h"
#include "perception/options.h"

namespace traytwin::perception {

struct GripperShape {
  double opening = 0.017;     ///< between the pads, fully open
  double pad_height = 0.012;  ///< along z
};

struct Grasp {
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();      ///< grasp point, on the axis
  Eigen::Vector3d closing_W = Eigen::Vector3d::UnitX();  ///< horizontal, unit
  double yaw = 0;          ///< angle of the closing direction about world z, in [-pi/2, pi/2)
  double width = 0;        ///< the part's extent along the closing direction over the pads
  bool fits = false;       ///< width plus a clearance per side within the opening
  std::string reason;      ///< why it does not fit
};

/// `up_W`: the tray's normal; `tray_diagonal_W`: a horizontal direction between neighbouring
/// holes, used to close on an upright part where the neighbours are farthest; `clearance`: the
/// room each jaw needs beyond the part (the options', or derived from the pose's uncertainty).
Grasp PlanGrasp(const Eigen::Isometry3d& X_WP, const PartShape& part, const GripperShape& gripper,
                const Eigen::Vector3d& up_W, const Eigen::Vector3d& tray_diagonal_W,
                const GraspOptions& options, double clearance);

/// Whether `g`'s width leaves each jaw `clearance` in the open gripper (`fits`, and the
/// `reason` when not): for a clearance that depends on the grasp found (its pose's uncertainty
/// along the closing direction).
void CheckOpening(const GripperShape& gripper, double clearance, Grasp* g);

}  // namespace traytwin::perception

#pragma once
/// The fast scorer: decides a pick from geometry alone, without physics. The open jaws are
/// swept down from the start of the descent to the grasp; if a pad's volume meets a neighbour
/// on the way, or clips the target by more than 0.15 mm (a shallower clip shoves it toward the
/// middle), the jaw landed on it. At the grasp, the target's cross-section over the pads'
/// height must lie between the pads, and its axis must pass in front of the pad faces (or
/// within 0.08 radii of their edges) for the closing pads to hold it rather than squeeze it
/// out sideways. The two tolerances are calibrated against the physics scorer.
///
/// Parts are their bounding cylinders; a cylinder's horizontal cross-section is an ellipse
/// (radius / cos(tilt) along the lean), tested exactly against each pad's rectangle at slices
/// 0.25 mm apart.

#include <Eigen/Geometry>
#include <vector>

#include "control/pick_plan.h"
#include "sim/cell.h"
#include "sim/pick.h"
#include "sim/scene.h"
#include "sim/tilt_geometry.h"

namespace traytwin::sim {

struct GeometricPick {
  /// Tool frame at the grasp: origin between the finger tips, x the closing direction, z up.
  Eigen::Isometry3d X_W_tool = Eigen::Isometry3d::Identity();
  /// Height of the descent's start above the grasp.
  double descent = 0;
  double tray_top_z = 0;
  PartDims part;
  GripperConfig gripper;
  /// How far the target can be shoved sideways in its hole (hole radius - part radius).
  double hole_clearance = 0;
  Eigen::Isometry3d X_W_target = Eigen::Isometry3d::Identity();
  std::vector<Eigen::Isometry3d> X_W_neighbours;
};

/// The pick `plan` on part k of `cell` as the geometric scorer sees it: the tool at the plan's
/// grasp, the descent from its start, and as neighbours the parts within 2.5 pitches that
/// `picker` has not taken out.
GeometricPick GeometricPickOf(const Cell& cell, const PickSimulator& picker, int k,
                              const control::PickPlan& plan);

/// Success, or the failure (jaw_on_part, jaw_on_neighbour, jaw_on_tray, missed, slipped) with
/// its detail. Lift, slip and grip width are not modelled and stay 0.
PickOutcome ScoreGeometric(const GeometricPick& pick);

}  // namespace traytwin::sim

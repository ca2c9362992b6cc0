#pragma once
/// The grasp of one part from its estimated pose: a point on the axis below the top, the
/// parallel gripper's closing direction and the wrist yaw, and whether the part's section fits
/// between the open jaws there.
///
/// ChooseGrasp searches the closing direction over the half circle (the jaws are symmetric),
/// at the configured depth below the top and, where no direction keeps clear there, at higher
/// grasps up to the highest the options allow, against what the frame shows around the part: each
/// candidate's open pads, swept from above every part's top down to the grasp, must keep clear of
/// the neighbours' fitted cylinders and of the points of neighbours that could not be fitted, by
/// three standard deviations of both poses (the part's and the neighbour's, or the sample's noise)
/// and the pads' landing tolerance. Of the candidates whose section fits between the jaws and that
/// keep clear, the one with the most room to spare wins: its slack is the smaller of the jaws' room
/// beyond the part and the pads' room from the nearest obstacle, each less what it needs.

#include <Eigen/Geometry>
#include <functional>
#include <string>
#include <vector>

#include "common/gripper_shape.h"
#include "perception/coarse_pose.h"
#include "perception/options.h"

namespace traytwin::perception {

struct Grasp {
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();         ///< grasp point, on the axis
  double depth_below_top = 0;                            ///< of the grasp point, along the axis
  Eigen::Vector3d closing_W = Eigen::Vector3d::UnitX();  ///< horizontal, unit
  double yaw = 0;      ///< angle of the closing direction about world z, in [-pi/2, pi/2)
  double width = 0;    ///< the part's extent along the closing direction over the pads
  bool fits = false;   ///< width plus a clearance per side within the opening
  std::string reason;  ///< why it does not fit
};

/// `up_W`: the tray's normal; `tray_diagonal_W`: a horizontal direction between neighbouring
/// holes, used to close on an upright part where the neighbours are farthest; `clearance`: the
/// room each jaw needs beyond the part (the options', or derived from the pose's uncertainty).
Grasp PlanGrasp(const Eigen::Isometry3d& X_WP, const PartDims& part, const GripperShape& gripper,
                const Eigen::Vector3d& up_W, const Eigen::Vector3d& tray_diagonal_W,
                const GraspOptions& options, double clearance);

/// Whether `g`'s width leaves each jaw `clearance` in the open gripper (`fits`, and the
/// `reason` when not): for a clearance that depends on the grasp found (its pose's uncertainty
/// along the closing direction).
void CheckOpening(const GripperShape& gripper, double clearance, Grasp* g);

/// What the pads must keep clear of around one part.
struct GraspObstacles {
  /// A neighbour's fitted pose as its bounding cylinder: the axis from `bottom_W` to `top_W`,
  /// and the standard deviation of its position across the vertical (the larger direction).
  struct Part {
    Eigen::Vector3d bottom_W = Eigen::Vector3d::Zero();
    Eigen::Vector3d top_W = Eigen::Vector3d::Zero();
    double radius = 0;
    double sigma = 0;
  };
  std::vector<Part> parts;
  /// The index in `parts` of the part the grasp is for, left out (-1: it is not among them).
  int self = -1;
  /// Depth samples that stand above the tray and belong to no fitted part, and their noise.
  std::vector<Eigen::Vector3d> points_W;
  double point_sigma = 0;
};

/// The chosen grasp and what the search found.
struct GraspChoice {
  Grasp grasp;  ///< the chosen candidate; when none is feasible, the one with the most slack
  bool feasible = false;  ///< a candidate fits between the jaws, keeps clear and can be reached
  int candidates = 0;     ///< closing directions tried, over every height tried
  int clear = 0;          ///< of them, those that fit between the jaws and keep clear
  int heights =
      0;  ///< grasp heights tried (the search stops at the first with a feasible direction)
  /// How far from the grasp axis obstacles were looked for: ObstacleReach, the most over the
  /// heights tried.
  double obstacle_reach = 0;
  /// Of `grasp`: how far its swept pads stay from the nearest obstacle (INFINITY: none within
  /// 10 mm beyond what the most uncertain obstacle would need)
  /// and what that obstacle needed; the room each jaw needs beyond the part.
  double clearance = 0;
  double clearance_needed = 0;
  double jaw_clearance = 0;
  std::string reason;  ///< why no candidate is feasible
};

/// The room each jaw needs beyond the part for a grasp point and closing direction (from the
/// pose's uncertainty there along it).
using JawNeed =
    std::function<double(const Eigen::Vector3d& grasp_W, const Eigen::Vector3d& closing_W)>;
/// The standard deviation of a grasp point across the vertical.
using GraspSigma = std::function<double(const Eigen::Vector3d& grasp_W)>;
using YawReach = std::function<std::string(const Eigen::Vector3d& grasp_W, double yaw)>;

/// The grasp point: on the axis, `depth_below_top` below the part's top (the options', or given).
Eigen::Vector3d GraspPoint(const Eigen::Isometry3d& X_WP, const PartDims& part,
                           const GraspOptions& options);
Eigen::Vector3d GraspPoint(const Eigen::Isometry3d& X_WP, const PartDims& part,
                           double depth_below_top);

/// The grasp depths ChooseGrasp tries, deepest first.
std::vector<double> GraspDepths(const GraspOptions& options);

/// How far the open pads' outer corners reach from the grasp axis.
double PadReach(const GripperShape& gripper);

/// How far from the grasp axis an obstacle can matter to the search: the pads' reach, what the
/// most uncertain obstacle needs (three standard deviations of its pose and the grasp's,
/// `sigma`, and the landing tolerance) and 10 mm more, within which the clearance is reported.
double ObstacleReach(const GripperShape& gripper, double sigma, double widest_obstacle_sigma);

/// Searches `yaw_candidates` closing directions evenly over the half circle, and the rule's
/// (PlanGrasp's) as well, at each of GraspDepths in turn until one has a feasible direction;
/// yaw_candidates 0 takes the rule's alone at depth_below_top, unchecked against the obstacles.
GraspChoice ChooseGrasp(const Eigen::Isometry3d& X_WP, const PartDims& part,
                        const GripperShape& gripper, const Eigen::Vector3d& up_W,
                        const Eigen::Vector3d& tray_diagonal_W, const GraspOptions& options,
                        const JawNeed& jaw_need, const GraspSigma& sigma,
                        const GraspObstacles& obstacles, const YawReach& reach);

/// How far the open pads, swept down from above to the grasp `g` (pads centred on g.p_W, up
/// `up_W`), stay from the cylinder (radius r, axis a to b) or the point p; negative: the
/// depth of the overlap across the vertical, 0 where it is only touched.
double PadClearance(const Grasp& g, const GripperShape& gripper, const Eigen::Vector3d& up_W,
                    const Eigen::Vector3d& a_W, const Eigen::Vector3d& b_W, double r);
double PadClearance(const Grasp& g, const GripperShape& gripper, const Eigen::Vector3d& up_W,
                    const Eigen::Vector3d& p_W);

}  // namespace traytwin::perception

#pragma once
/// The simulator's ground truth for one frame (gt.json): where every part really is, for
/// scoring perception. Lengths in metres, angles in degrees where the key says so.

#include <Eigen/Geometry>
#include <array>
#include <string>
#include <vector>

namespace traytwin::perception {

struct PartTruth {
  std::array<int, 2> hole{};  ///< [row, col]
  int mask_id = 0;            ///< value of the part's pixels in mask.png
  Eigen::Isometry3d X_WP = Eigen::Isometry3d::Identity();  ///< part frame: axis centre, z = axis
  Eigen::Vector3d axis_W = Eigen::Vector3d::UnitZ();       ///< unit, out of the hole
  Eigen::Vector3d top_W = Eigen::Vector3d::Zero();         ///< axis end out of the hole
  Eigen::Vector3d bottom_W = Eigen::Vector3d::Zero();      ///< axis end in the hole
  double tilt_deg = 0;                                     ///< settled tilt from the hole axis
  double requested_tilt_deg = 0;  ///< the tilt the scene drew (0 for upright parts)
  /// [x0, y0, x1, y1] pixels of the visible part, inclusive; all -1 when not visible.
  std::array<int, 4> bbox{-1, -1, -1, -1};
  double visible_fraction = 0;  ///< visible pixels / pixels with nothing in front
  bool settled = true;          ///< came to rest
  bool in_hole = true;          ///< ended in its hole
};

struct GroundTruth {
  int seed = 0;
  /// The true poses of the camera and of the tray's top-surface centre (camera.json and
  /// tray.json carry the calibrated ones, which the scene's calibration errors move). Identity
  /// when a gt.json predates them (`has_poses` false).
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_WT = Eigen::Isometry3d::Identity();
  bool has_poses = false;
  std::vector<PartTruth> parts;
};

}  // namespace traytwin::perception

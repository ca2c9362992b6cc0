#pragma once
/// Where everything stands before physics: the tray's holes in the world, which holes hold a
/// part, how each part rests (upright or tilted on a seat), and the camera pose. A pure
/// function of the scene and its seed.

#include <Eigen/Geometry>
#include <vector>

#include "perception/camera.h"
#include "sim/part_geometry.h"
#include "sim/scene.h"
#include "sim/tilt_geometry.h"

namespace traytwin::sim {

/// Height above its rest pose from which each part is dropped into place.
inline constexpr double kStartLift = 3e-4;

struct HolePlacement {
  int row = 0, col = 0;
  /// Hole frame: centre of the hole's top edge, axes of the tray.
  Eigen::Isometry3d X_WH = Eigen::Isometry3d::Identity();
  /// The wedge under a tilted part (it stays when the part is picked).
  bool has_seat = false;
  Seat seat;
};

struct PartPlacement {
  int row = 0, col = 0;
  int hole_index = 0;  ///< index into Layout::holes (row-major)
  int mask_id = 0;     ///< 1-based instance id in mask.png
  bool tilted = false;
  double requested_tilt = 0;  ///< radians
  double azimuth = 0;         ///< lean direction about the world z axis, radians
  PartRest rest;              ///< in the hole frame
  Eigen::Isometry3d X_WP = Eigen::Isometry3d::Identity();  ///< start pose in the world
};

struct Layout {
  Eigen::Isometry3d X_WT = Eigen::Isometry3d::Identity();  ///< tray top-surface centre
  HoleGeometry hole;
  PartDims part;
  double max_tilt = 0;
  std::vector<HolePlacement> holes;  ///< row-major, rows * cols
  std::vector<PartPlacement> parts;  ///< row-major over filled holes
};

/// Tray frame T in the world.
Eigen::Isometry3d TrayPose(const TrayConfig& tray);

/// Centre of hole (row, col) in the tray frame. Row 0 is on the tray's +y side, column 0 on
/// its -x side, so the camera's default view reads the tray like a page.
Eigen::Vector3d HoleCentreInTray(const TrayConfig& tray, int row, int col);

/// Holes, filled holes and part rests drawn from the scene's seed.
Layout BuildLayout(const Scene& scene, const PartDims& part);

/// Pose of the RGB-D camera in the world (OpenCV axes).
Eigen::Isometry3d CameraPose(const CameraConfig& camera, const Eigen::Isometry3d& X_WT);

perception::CameraIntrinsics CameraIntrinsicsOf(const CameraConfig& camera);

}  // namespace traytwin::sim

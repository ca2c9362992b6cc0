#pragma once
/// What a perception pipeline may know about the tray before it sees a frame: its hole array,
/// measured once at cell calibration (tray.json in a frame directory; lengths in metres).

#include <Eigen/Geometry>
#include <array>
#include <string>
#include <vector>

namespace traytwin::perception {

struct TrayHole {
  std::array<int, 2> hole{};                      ///< [row, col]
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();  ///< centre of the hole's top edge
};

struct TrayPrior {
  int rows = 0, cols = 0;
  double pitch = 0, hole_diameter = 0, hole_depth = 0;
  /// The top face's border beyond the outer hole cells (its outline is cols x pitch + 2 margin
  /// by rows x pitch + 2 margin, centred on X_WT) and the tray's thickness below it; 0 when
  /// unknown (a tray.json without them).
  double margin = 0, thickness = 0;
  Eigen::Isometry3d X_WT = Eigen::Isometry3d::Identity();  ///< tray top-surface centre, z up
  std::vector<TrayHole> holes;                             ///< row-major
};

/// The most rows or columns a tray.json may give.
inline constexpr int kMaxTraySide = 256;

}  // namespace traytwin::perception

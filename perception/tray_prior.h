#pragma once
/// What a perception pipeline may know about the tray before it sees a frame: its hole array,
/// measured once at cell calibration (tray.json in a frame directory; lengths in metres).

#include <array>
#include <string>
#include <vector>

#include <Eigen/Geometry>

namespace traytwin::perception {

struct TrayHole {
  std::array<int, 2> hole{};  ///< [row, col]
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();  ///< centre of the hole's top edge
};

struct TrayPrior {
  int rows = 0, cols = 0;
  double pitch = 0, hole_diameter = 0, hole_depth = 0;
  Eigen::Isometry3d X_WT = Eigen::Isometry3d::Identity();  ///< tray top-surface centre, z up
  std::vector<TrayHole> holes;  ///< row-major
};

TrayPrior ReadTrayPrior(const std::string& path);
void WriteTrayPrior(const std::string& path, const TrayPrior& tray);

}  // namespace traytwin::perception

#pragma once
/// A scene's cell as one MJCF file that behaves in stock MuJoCo 2.2.2 (`mujoco-simulate`, plain
/// `mj_step`, no traytwin code loaded) as it does in traytwin.
///
/// The file starts where traytwin's parts come to rest: the part bodies are written at the poses
/// Cell::Settle reached, so qpos0 is the settled state. Keyframes: `settled` (qpos0, ctrl 0) and
/// `park` (qpos0, the gripper held open). The arm is laid out parked and its servos take their
/// targets as offsets from the parked joint angles, so ctrl 0 holds it parked; joint angles
/// (qpos) are the ones traytwin's kinematics use. The hole floors are boxes (see
/// MjcfOptions::stock_mujoco).

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "sim/scene.h"
#include "sim/settle.h"

namespace traytwin::sim {

struct StockMjcf {
  std::string xml;
  /// How the parts settled in traytwin's own model (the poses the file starts from).
  SettleReport settle;
  /// Part k's settled pose in the world, where the file's body part_<k> starts.
  std::vector<Eigen::Isometry3d> part_poses;
  int nbody = 0;
  int ngeom = 0;
  int nkey = 0;
};

/// Builds and settles the cell of `scene`, then writes and compiles its stock MuJoCo file.
/// Throws what Cell throws for a scene it refuses, and MujocoError if the file does not compile.
StockMjcf ExportStockMjcf(Scene scene);

}  // namespace traytwin::sim

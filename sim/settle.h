#pragma once
/// Lets the parts come to rest in their holes under gravity and reports how each ended up.

#include <mujoco/mujoco.h>

#include <string>
#include <vector>

#include "sim/layout.h"
#include "sim/scene.h"

namespace traytwin::sim {

struct PartSettle {
  bool at_rest = false;      ///< mean speeds over the last window below the thresholds
  bool in_hole = false;      ///< bottom of the axis inside its hole
  double tilt = 0;           ///< angle of the axis from the hole's axis, radians
  double speed = 0;          ///< m/s at the end
  double angular_speed = 0;  ///< rad/s at the end
  /// Empty when at rest in its hole, else what is wrong.
  std::string problem;
};

struct SettleReport {
  bool all_at_rest = false;
  bool all_in_hole = false;
  double sim_time = 0;   ///< simulated seconds
  double wall_time = 0;  ///< seconds
  int steps = 0;
  std::vector<PartSettle> parts;
  /// MuJoCo warnings raised since they were last taken (building the model included), and
  /// buffer overflows or instabilities while settling
  std::vector<std::string> warnings;
};

/// The part k body's free-joint address in qpos and qvel.
struct PartJoint {
  int body = -1;
  int qpos = -1;
  int qvel = -1;
};

/// Steps the physics in windows of physics.settle_hold until, over one window, every part's mean
/// speed and turning rate stay below physics.settle_speed and settle_angular_speed, or until
/// physics.settle_max has passed; then checks every part against its hole.
SettleReport Settle(const mjModel* m, mjData* d, const std::vector<PartJoint>& joints,
                    const Layout& layout, const PhysicsConfig& physics);

/// Checks (in hole, tilt) of part k against its hole without stepping.
PartSettle InspectPart(const mjData* d, const PartJoint& joint, const Layout& layout, int k);

}  // namespace traytwin::sim

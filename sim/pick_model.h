#pragma once
/// The model one pick runs in (pick.cc builds one per pick from the parts it can touch) and the
/// addresses the pick needs in it: the arm's joints and actuators, the gripper's, the pads and
/// the live parts, the target first.

#include <mujoco/mujoco.h>

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "control/pick_plan.h"
#include "sim/mujoco_runtime.h"

namespace traytwin::sim {

struct PickModel {
  ModelPtr model;
  DataPtr data;
  int arm_qpos[4], arm_dof[4], arm_act[4];
  double lead[4];  // damping / kp of each arm joint
  int finger_qpos = -1, follower_qpos = -1, grip_act = -1, tool_site = -1;
  int pad_geom[2];
  std::vector<int> part_geom, part_qpos, part_qvel;

  // Loads `xml` (BuildMjcf's, with `n_parts` parts) and finds the addresses in it.
  PickModel(const std::string& xml, int n_parts);

  // Live part i's pose, world frame.
  Eigen::Isometry3d PartPose(int i) const;
  // The tool site's pose, world frame.
  Eigen::Isometry3d ToolPose() const;
  // The arm's joints now.
  control::JointPosition Arm() const;
  // One physics step tracking `segment` at its time t.
  void Step(const control::Segment& segment, double t, double grip_force);
};

}  // namespace traytwin::sim

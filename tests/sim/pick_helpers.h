#pragma once
// Picks planned from a part's true pose, optionally moved off it, for the pick tests.

#include <mujoco/mujoco.h>

#include <algorithm>
#include <vector>

#include "control/pick_plan.h"
#include "perception/grasp.h"
#include "sim/cell.h"
#include "sim/pick.h"
#include "sim/tray_run.h"

namespace traytwin::sim::test_picks {

/// The grasp perception would give for part k if it saw the true pose, moved by `offset_W`
/// and with the closing direction turned by `yaw_offset`.
inline control::PickTarget TrueGrasp(const Cell& cell, const PickSimulator& picker, int k,
                                     const Eigen::Vector3d& offset_W = Eigen::Vector3d::Zero(),
                                     double yaw_offset = 0) {
  const Scene& scene = cell.scene();
  const GripperShape gripper = GripperShapeOf(scene);
  const PartDims shape{cell.layout().part.radius, cell.layout().part.length};
  const perception::Grasp g =
      perception::PlanGrasp(cell.PartPose(k), shape, gripper, Eigen::Vector3d::UnitZ(),
                            Eigen::Vector3d(1, 1, 0).normalized(), scene.perception.grasp, 0.001);
  control::PickTarget t;
  t.grasp_W = g.p_W + offset_W;
  t.yaw = g.yaw + yaw_offset;
  t.part_below_grasp = g.p_W.z() - picker.LowestPoint(k);
  return t;
}

/// The closing direction of the true grasp of part k, world.
inline Eigen::Vector3d TrueClosing(const Cell& cell, int k) {
  const Scene& scene = cell.scene();
  const perception::Grasp g = perception::PlanGrasp(
      cell.PartPose(k), {cell.layout().part.radius, cell.layout().part.length},
      {scene.gripper.opening, scene.gripper.pad_height}, Eigen::Vector3d::UnitZ(),
      Eigen::Vector3d(1, 1, 0).normalized(), scene.perception.grasp, 0.001);
  return g.closing_W;
}

/// The pick of `target` starting from the park position.
inline control::PickPlan PlanFromPark(const Cell& cell, const control::PickTarget& target) {
  const Scene& scene = cell.scene();
  const control::JointPosition park{scene.robot.park_j1, scene.robot.park_j2, 0,
                                    scene.robot.park_j4};
  return control::PlanPick(ScaraModelOf(scene), scene.robot.limits, scene.pick,
                           PickCellOf(scene, cell.layout()), target, park);
}

/// The cell's state (all parts where they settled), to start each trial from.
class CellState {
 public:
  explicit CellState(const Cell& cell)
      : qpos_(cell.data()->qpos, cell.data()->qpos + cell.model()->nq) {}
  void Restore(Cell& cell) const {
    std::copy(qpos_.begin(), qpos_.end(), cell.data()->qpos);
    mju_zero(cell.data()->qvel, cell.model()->nv);
    mj_kinematics(cell.model(), cell.data());
  }

 private:
  std::vector<mjtNum> qpos_;
};

}  // namespace traytwin::sim::test_picks

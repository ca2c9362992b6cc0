#include "sim/pick_model.h"

#include "sim/mjcf_builder.h"

namespace traytwin::sim {

PickModel::PickModel(const std::string& xml, int n_parts)
    : model(LoadModelFromXml(xml)), data(MakeData(model.get())) {
  const mjModel* m = model.get();
  for (int j = 0; j < 4; ++j) {
    const int joint = RequireId(m, mjOBJ_JOINT, mjcf_names::kJoints[j]);
    arm_qpos[j] = m->jnt_qposadr[joint];
    arm_dof[j] = m->jnt_dofadr[joint];
    arm_act[j] = RequireId(m, mjOBJ_ACTUATOR, mjcf_names::kArmActuators[j]);
    lead[j] = m->dof_damping[arm_dof[j]] / m->actuator_gainprm[mjNGAIN * arm_act[j]];
  }
  finger_qpos = m->jnt_qposadr[RequireId(m, mjOBJ_JOINT, mjcf_names::kFingerJoint)];
  follower_qpos = m->jnt_qposadr[RequireId(m, mjOBJ_JOINT, mjcf_names::kFollowerFingerJoint)];
  grip_act = RequireId(m, mjOBJ_ACTUATOR, mjcf_names::kGripActuator);
  tool_site = RequireId(m, mjOBJ_SITE, mjcf_names::kToolSite);
  for (int s = 0; s < 2; ++s) pad_geom[s] = RequireId(m, mjOBJ_GEOM, mjcf_names::kPads[s]);
  for (int i = 0; i < n_parts; ++i) {
    const std::string name = mjcf_names::kPartPrefix + std::to_string(i);
    const int body = RequireId(m, mjOBJ_BODY, name);
    const int joint = m->body_jntadr[body];
    part_geom.push_back(RequireId(m, mjOBJ_GEOM, name));
    part_qpos.push_back(m->jnt_qposadr[joint]);
    part_qvel.push_back(m->jnt_dofadr[joint]);
  }
}

Eigen::Isometry3d PickModel::PartPose(int i) const {
  const mjtNum* q = data->qpos + part_qpos[i];
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(q[0], q[1], q[2]);
  X.linear() = Eigen::Quaterniond(q[3], q[4], q[5], q[6]).normalized().toRotationMatrix();
  return X;
}

Eigen::Isometry3d PickModel::ToolPose() const {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Map<const Eigen::Vector3d>(data->site_xpos + 3 * tool_site);
  X.linear() = Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>>(data->site_xmat +
                                                                              9 * tool_site);
  return X;
}

control::JointPosition PickModel::Arm() const {
  const mjtNum* q = data->qpos;
  return {q[arm_qpos[0]], q[arm_qpos[1]], q[arm_qpos[2]], q[arm_qpos[3]]};
}

void PickModel::Step(const control::Segment& segment, double t, double grip_force) {
  mjData* d = data.get();
  const auto q = control::AsArray(segment.move.PositionAt(t));
  const auto v = control::AsArray(segment.move.VelocityAt(t));
  for (int j = 0; j < 4; ++j) {
    d->ctrl[arm_act[j]] = q[j] + lead[j] * v[j];
    // the servo drives carry the arm's own weight, as an industrial controller's do
    d->qfrc_applied[arm_dof[j]] = d->qfrc_bias[arm_dof[j]];
  }
  if (segment.kind == control::SegmentKind::kClose) d->ctrl[grip_act] = grip_force;
  if (segment.kind == control::SegmentKind::kOpen) d->ctrl[grip_act] = -grip_force;
  mj_step(model.get(), d);
}

}  // namespace traytwin::sim

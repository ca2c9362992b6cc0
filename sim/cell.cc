#include "sim/cell.h"

#include "sim/mjcf_builder.h"

namespace traytwin::sim {

namespace {

// The scene, refused before anything is built from it when it is not one LoadScene would
// accept (a scene changed in code: a test's, a library user's).
Scene Checked(Scene scene) {
  CheckScene(scene);
  return scene;
}

}  // namespace

Cell::Cell(Scene scene)
    : scene_(Checked(std::move(scene))),
      geometry_(ResolvePartGeometry(scene_.part, scene_.base_dir)),
      layout_(BuildLayout(scene_, geometry_.dims)),
      mjcf_(BuildMjcf(scene_, layout_, geometry_)),
      model_(LoadModelFromXml(mjcf_)),
      data_(MakeData(model_.get())) {
  const mjModel* m = model_.get();
  park_key_ = RequireId(m, mjOBJ_KEY, mjcf_names::kParkKey);
  for (int k = 0; k < static_cast<int>(layout_.parts.size()); ++k) {
    const std::string name = mjcf_names::kPartPrefix + std::to_string(k);
    PartJoint j;
    j.body = RequireId(m, mjOBJ_BODY, name);
    const int joint = m->body_jntadr[j.body];
    j.qpos = m->jnt_qposadr[joint];
    j.qvel = m->jnt_dofadr[joint];
    joints_.push_back(j);
    part_geoms_.push_back(RequireId(m, mjOBJ_GEOM, name));
  }
  Reset();
}

void Cell::Reset() {
  mj_resetDataKeyframe(model_.get(), data_.get(), park_key_);
  mj_forward(model_.get(), data_.get());
}

Eigen::Isometry3d Cell::PartPose(int k) const { return BodyPose(data_.get(), joints_[k].body); }

SettleReport Cell::Settle() {
  return sim::Settle(model_.get(), data_.get(), joints_, layout_, scene_.physics);
}

}  // namespace traytwin::sim

#pragma once
/// A built cell: the scene, its layout, the compiled MuJoCo model and its state.

#include <string>
#include <vector>

#include "sim/layout.h"
#include "sim/mujoco_runtime.h"
#include "sim/part_geometry.h"
#include "sim/scene.h"
#include "sim/settle.h"

namespace traytwin::sim {

class Cell {
 public:
  /// Builds the layout and model of a scene, in the parked start state. A scene LoadScene would
  /// refuse (one changed in code) is refused with the same message (CheckScene).
  explicit Cell(Scene scene);

  const Scene& scene() const { return scene_; }
  const Layout& layout() const { return layout_; }
  const PartGeometry& part_geometry() const { return geometry_; }
  const std::string& mjcf() const { return mjcf_; }
  const mjModel* model() const { return model_.get(); }
  /// For experiments that change the model in place (a removed geom, a stiffer contact).
  mjModel* mutable_model() { return model_.get(); }
  mjData* data() { return data_.get(); }
  const mjData* data() const { return data_.get(); }

  int num_parts() const { return static_cast<int>(joints_.size()); }
  const PartJoint& part_joint(int k) const { return joints_[k]; }
  /// Geom id of part k.
  int part_geom(int k) const { return part_geoms_[k]; }
  /// Current pose of part k's frame in the world.
  Eigen::Isometry3d PartPose(int k) const;

  /// Back to the start state (parts as laid out, arm parked).
  void Reset();
  SettleReport Settle();

 private:
  Scene scene_;
  PartGeometry geometry_;
  Layout layout_;
  std::string mjcf_;
  ModelPtr model_;
  DataPtr data_;
  int park_key_ = -1;
  std::vector<PartJoint> joints_;
  std::vector<int> part_geoms_;
};

}  // namespace traytwin::sim

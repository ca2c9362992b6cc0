#pragma once
/// The parallel gripper's pads, as the scene gives them and as perception (which grasps fit)
/// and the pick plan (how low the pads go) both use them: one definition and one default.

#include "common/yaml_fields.h"

namespace traytwin {

struct GripperShape {
  double opening = 0.017;        ///< between the pads, fully open (the paper's gripper: 17 mm)
  double pad_height = 0.012;     ///< along z
  double pad_thickness = 0.003;  ///< along the closing direction
  double pad_width = 0.008;      ///< across the closing direction

  void Fields(yaml::FieldVisitor& v);
  /// Empty when every field lies within its range (the schema table's); else the first that does
  /// not.
  yaml::FieldError Validate() const;
};

}  // namespace traytwin

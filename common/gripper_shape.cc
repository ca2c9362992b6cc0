#include "common/gripper_shape.h"

namespace traytwin {

void GripperShape::Fields(yaml::FieldVisitor& v) {
  using yaml::Unit;
  v.Number("opening_mm", &opening, Unit::kMm, {2, 200}, "distance between the pads fully open");
  v.Number("pad_thickness_mm", &pad_thickness, Unit::kMm, {0.5, 50}, "pad size across the jaw");
  v.Number("pad_width_mm", &pad_width, Unit::kMm, {1, 100}, "pad size along the jaw face");
  v.Number("pad_height_mm", &pad_height, Unit::kMm, {1, 100}, "pad size along z");
}

yaml::FieldError GripperShape::Validate() const { return yaml::CheckFields(*this); }

}  // namespace traytwin

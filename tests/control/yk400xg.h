#pragma once
// A YK400XG-like arm for the control tests (ScaraModel's defaults), mounted as the default
// scene mounts it and turned.

#include "control/scara_model.h"

namespace traytwin::control {

inline ScaraModel Yk400xg() {
  ScaraModel m;
  m.base_position = {-0.25, 0.0, -0.022};
  m.base_yaw = 0.3;
  return m;
}

}  // namespace traytwin::control

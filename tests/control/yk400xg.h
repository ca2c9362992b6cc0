#pragma once
// A YK400XG-like arm for the control tests, as the default scene mounts it.

#include <cmath>

#include "control/scara_model.h"
#include "common/units.h"

namespace traytwin::control {


inline ScaraModel Yk400xg() {
  ScaraModel m;
  m.base_position = {-0.25, 0.0, -0.022};
  m.base_yaw = 0.3;
  m.j1_limit = 132 * kRadPerDeg;
  m.j2_limit = 150 * kRadPerDeg;
  m.j4_limit = 360 * kRadPerDeg;
  return m;
}

}  // namespace traytwin::control

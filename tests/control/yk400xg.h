#pragma once
// A YK400XG-like arm for the control tests, as the default scene mounts it.

#include <cmath>

#include "control/scara_model.h"

namespace traytwin::control {

inline constexpr double kDeg = M_PI / 180;

inline ScaraModel Yk400xg() {
  ScaraModel m;
  m.base_position = {-0.25, 0.0, -0.022};
  m.base_yaw = 0.3;
  m.j1_limit = 132 * kDeg;
  m.j2_limit = 150 * kDeg;
  m.j4_limit = 360 * kDeg;
  return m;
}

}  // namespace traytwin::control

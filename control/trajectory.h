#pragma once
/// Joint-space motions of the SCARA arm: each joint follows a trapezoidal velocity profile
/// (or a triangular one for short moves) within its speed and acceleration limits, and all
/// four joints start and stop together, so the tool moves along one straight line in joint
/// space. For a SCARA a move of J3 alone is a straight vertical move of the tool.

#include <array>

#include "common/units.h"
#include "common/yaml_fields.h"
#include "control/scara_model.h"

namespace traytwin::control {

/// Per joint: J1, J2, J4 in rad/s and rad/s^2, J3 in m/s and m/s^2. The defaults are those
/// of a YK400XG-class arm: 420, 720 and 2600 deg/s, 1.1 m/s; 2500, 4000 and 15000 deg/s^2,
/// 6 m/s^2.
struct JointLimits {
  std::array<double, 4> speed{420 * kRadPerDeg, 720 * kRadPerDeg, 1.1, 2600 * kRadPerDeg};
  std::array<double, 4> accel{2500 * kRadPerDeg, 4000 * kRadPerDeg, 6.0, 15000 * kRadPerDeg};

  /// The rated speed and acceleration keys of a scene's `robot:` section.
  void Fields(yaml::FieldVisitor& v);
  /// Empty when every field lies within its range (the schema table's); else the first that does
  /// not.
  yaml::FieldError Validate() const;
};

/// One joint's profile over a move of duration T: accelerate at `accel` to `cruise`, hold,
/// decelerate.
struct JointProfile {
  double start = 0, distance = 0;  ///< signed
  double accel = 0, cruise = 0;    ///< magnitudes
  double ramp = 0;                 ///< accelerating time (= decelerating time)
  double duration = 0;

  double Position(double t) const;
  double Velocity(double t) const;
};

/// A synchronised move between two joint positions.
struct JointMove {
  JointPosition from, to;
  std::array<JointProfile, 4> joints;
  double duration = 0;

  JointPosition PositionAt(double t) const;
  JointPosition VelocityAt(double t) const;
};

/// The fastest synchronised move within `limits` scaled by `speed_scale` (0-1] on every
/// joint's speed.
JointMove PlanMove(const JointPosition& from, const JointPosition& to, const JointLimits& limits,
                   double speed_scale = 1.0);

/// Joint values as an array in J1..J4 order, and back.
std::array<double, 4> AsArray(const JointPosition& q);
JointPosition FromArray(const std::array<double, 4>& a);

}  // namespace traytwin::control

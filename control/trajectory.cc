#include "control/trajectory.h"

#include <algorithm>
#include <cmath>

namespace traytwin::control {
namespace {

// Shortest time to cover `d` (>= 0) at most at speed v and acceleration a.
double FastestTime(double d, double v, double a) {
  if (d <= 0) return 0;
  return d <= v * v / a ? 2 * std::sqrt(d / a) : d / v + v / a;
}

// The profile covering `d` in exactly T (>= the fastest time) accelerating at a: the cruise
// speed solves d = v (T - v / a).
JointProfile Fit(double start, double signed_d, double a, double T) {
  JointProfile p;
  p.start = start;
  p.distance = signed_d;
  p.duration = T;
  const double d = std::fabs(signed_d);
  if (d <= 0 || T <= 0) return p;
  const double disc = std::max(0.0, a * a * T * T - 4 * a * d);
  p.accel = a;
  p.cruise = 0.5 * (a * T - std::sqrt(disc));
  p.ramp = p.cruise / a;
  return p;
}

}  // namespace

double JointProfile::Position(double t) const {
  if (distance == 0 || duration <= 0) return start;
  t = std::clamp(t, 0.0, duration);
  const double sign = distance > 0 ? 1.0 : -1.0;
  double s;
  if (t < ramp) {
    s = 0.5 * accel * t * t;
  } else if (t <= duration - ramp) {
    s = 0.5 * accel * ramp * ramp + cruise * (t - ramp);
  } else {
    const double left = duration - t;
    s = std::fabs(distance) - 0.5 * accel * left * left;
  }
  return start + sign * s;
}

double JointProfile::Velocity(double t) const {
  if (distance == 0 || duration <= 0 || t <= 0 || t >= duration) return 0;
  const double sign = distance > 0 ? 1.0 : -1.0;
  if (t < ramp) return sign * accel * t;
  if (t <= duration - ramp) return sign * cruise;
  return sign * accel * (duration - t);
}

std::array<double, 4> AsArray(const JointPosition& q) { return {q.j1, q.j2, q.j3, q.j4}; }

JointPosition FromArray(const std::array<double, 4>& a) { return {a[0], a[1], a[2], a[3]}; }

JointPosition JointMove::PositionAt(double t) const {
  std::array<double, 4> q;
  for (int j = 0; j < 4; ++j) q[j] = joints[j].Position(t);
  return FromArray(q);
}

JointPosition JointMove::VelocityAt(double t) const {
  std::array<double, 4> v;
  for (int j = 0; j < 4; ++j) v[j] = joints[j].Velocity(t);
  return FromArray(v);
}

JointMove PlanMove(const JointPosition& from, const JointPosition& to, const JointLimits& limits,
                   double speed_scale) {
  JointMove move;
  move.from = from;
  move.to = to;
  const auto a = AsArray(from), b = AsArray(to);
  speed_scale = std::clamp(speed_scale, 1e-3, 1.0);
  // one path parameter s from 0 to 1 drives every joint (q = from + s (to - from)), so its
  // speed and acceleration are bounded by the joint that each limit binds first
  double s_speed = HUGE_VAL, s_accel = HUGE_VAL;
  for (int j = 0; j < 4; ++j) {
    const double d = std::fabs(b[j] - a[j]);
    if (d <= 0) continue;
    s_speed = std::min(s_speed, speed_scale * limits.speed[j] / d);
    s_accel = std::min(s_accel, limits.accel[j] / d);
  }
  if (!std::isfinite(s_speed)) {  // no joint moves
    for (int j = 0; j < 4; ++j) move.joints[j].start = a[j];
    return move;
  }
  move.duration = FastestTime(1.0, s_speed, s_accel);
  const JointProfile s = Fit(0.0, 1.0, s_accel, move.duration);
  for (int j = 0; j < 4; ++j) {
    JointProfile& p = move.joints[j];
    const double d = b[j] - a[j];
    p.start = a[j];
    p.distance = d;
    p.duration = move.duration;
    if (d == 0) continue;
    p.accel = std::fabs(d) * s.accel;
    p.cruise = std::fabs(d) * s.cruise;
    p.ramp = s.ramp;
  }
  return move;
}

void JointLimits::Fields(yaml::FieldVisitor& v) {
  using yaml::Range;
  using yaml::Unit;
  static const std::string speed_keys[4] = {"j1_speed_deg_s", "j2_speed_deg_s", "j3_speed_mm_s",
                                            "j4_speed_deg_s"};
  static const std::string accel_keys[4] = {"j1_accel_deg_s2", "j2_accel_deg_s2", "j3_accel_mm_s2",
                                            "j4_accel_deg_s2"};
  static const std::string speed_docs[4] = {"J1 rated speed", "J2 rated speed",
                                            "J3 (quill) rated speed", "J4 (wrist) rated speed"};
  static const std::string accel_docs[4] = {"J1 acceleration", "J2 acceleration", "J3 acceleration",
                                            "J4 acceleration"};
  for (int j = 0; j < 4; ++j) {
    const bool linear = j == 2;
    v.Number(speed_keys[j].c_str(), &speed[j], linear ? Unit::kMmPerS : Unit::kDegPerS,
             Range{1, 10000}, speed_docs[j].c_str());
  }
  for (int j = 0; j < 4; ++j) {
    const bool linear = j == 2;
    v.Number(accel_keys[j].c_str(), &accel[j], linear ? Unit::kMmPerS2 : Unit::kDegPerS2,
             Range{10, 1e6}, accel_docs[j].c_str());
  }
}

yaml::FieldError JointLimits::Validate() const { return yaml::CheckFields(*this); }

}  // namespace traytwin::control

#include "control/scara_model.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "common/units.h"

namespace traytwin::control {
namespace {

std::string Mm(double metres) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f mm", metres * 1000);
  return buf;
}

std::string Deg(double radians) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f deg", radians * 180 / kPi);
  return buf;
}

double Distance(const JointPosition& a, const JointPosition& b) {
  return std::pow(WrapAngle(a.j1 - b.j1), 2) + std::pow(WrapAngle(a.j2 - b.j2), 2) +
         std::pow(a.j4 - b.j4, 2);
}

}  // namespace

double WrapAngle(double a) {
  a = std::fmod(a + kPi, 2 * kPi);
  if (a < 0) a += 2 * kPi;
  return a - kPi;
}

ToolPose ForwardKinematics(const ScaraModel& m, const JointPosition& q) {
  const double a1 = m.base_yaw + q.j1;
  const double a12 = a1 + q.j2;
  ToolPose pose;
  pose.p_W = m.base_position + Eigen::Vector3d(m.link1 * std::cos(a1) + m.link2 * std::cos(a12),
                                               m.link1 * std::sin(a1) + m.link2 * std::sin(a12),
                                               m.column_height - m.tool_length - q.j3);
  pose.yaw = a12 + q.j4;
  return pose;
}

IkResult InverseKinematics(const ScaraModel& m, const ToolPose& target, const JointPosition& seed) {
  IkResult result;
  if (!target.p_W.allFinite() || !std::isfinite(target.yaw)) {
    result.reason = "target is not finite";
    return result;
  }
  const Eigen::Vector3d d = target.p_W - m.base_position;
  const double c = std::cos(-m.base_yaw), s = std::sin(-m.base_yaw);
  const double x = c * d.x() - s * d.y();
  const double y = s * d.x() + c * d.y();
  const double r2 = x * x + y * y;
  const double r = std::sqrt(r2);
  const double r_min = std::fabs(m.link1 - m.link2), r_max = m.link1 + m.link2;
  if (r > r_max || r < r_min) {
    result.reason = "target is " + Mm(r) + " from the J1 axis; the arm reaches " + Mm(r_min) +
                    " to " + Mm(r_max);
    return result;
  }
  const double j3 = m.ToolTopZ() - target.p_W.z();
  if (j3 < -1e-12 || j3 > m.z_stroke + 1e-12) {
    result.reason = "target height " + Mm(target.p_W.z()) + " is outside the Z stroke " +
                    Mm(m.ToolBottomZ()) + " to " + Mm(m.ToolTopZ());
    return result;
  }
  const double cos_j2 =
      std::clamp((r2 - m.link1 * m.link1 - m.link2 * m.link2) / (2 * m.link1 * m.link2), -1.0, 1.0);
  std::string limit_reason;
  bool found = false;
  for (double sign : {1.0, -1.0}) {
    JointPosition q;
    q.j2 = sign * std::acos(cos_j2);
    q.j1 = WrapAngle(std::atan2(y, x) -
                     std::atan2(m.link2 * std::sin(q.j2), m.link1 + m.link2 * std::cos(q.j2)));
    q.j3 = std::clamp(j3, 0.0, m.z_stroke);
    // the wrist angle nearest the seed among the equivalent turns within the limit
    const double base_j4 = WrapAngle(target.yaw - m.base_yaw - q.j1 - q.j2);
    double best = NAN;
    for (int turn = -2; turn <= 2; ++turn) {
      const double j4 = base_j4 + 2 * kPi * turn;
      if (std::fabs(j4) > m.j4_limit + 1e-12) continue;
      if (std::isnan(best) || std::fabs(j4 - seed.j4) < std::fabs(best - seed.j4)) best = j4;
    }
    if (std::fabs(q.j1) > m.j1_limit) {
      limit_reason = "J1 would be " + Deg(q.j1) + ", beyond its limit of " + Deg(m.j1_limit);
      continue;
    }
    if (std::fabs(q.j2) > m.j2_limit) {
      limit_reason = "J2 would be " + Deg(q.j2) + ", beyond its limit of " + Deg(m.j2_limit);
      continue;
    }
    if (std::isnan(best)) {
      limit_reason = "J4 would be " + Deg(base_j4) + ", beyond its limit of " + Deg(m.j4_limit);
      continue;
    }
    q.j4 = best;
    if (!found || Distance(q, seed) < Distance(result.q, seed)) result.q = q;
    found = true;
  }
  result.ok = found;
  if (!found) result.reason = limit_reason;
  return result;
}

std::string GraspReachProblem(const ScaraModel& model, const Eigen::Vector3d& grasp_W, double yaw,
                              double pad_height) {
  ToolPose target;
  target.p_W = grasp_W - Eigen::Vector3d(0, 0, 0.5 * pad_height);
  target.yaw = yaw;
  const IkResult ik = InverseKinematics(model, target);
  return ik.ok ? std::string() : ik.reason;
}

void ScaraModel::Fields(yaml::FieldVisitor& v) {
  using yaml::Unit;
  v.Vector3("base_position_mm", &base_position, Unit::kMm, {-5000, 5000},
            "mount point of the base on the table, world");
  v.Number("base_yaw_deg", &base_yaw, Unit::kDeg, {-180, 180}, "direction of the arm at J1 = 0");
  v.Number("link1_mm", &link1, Unit::kMm, {50, 2000}, "J1 axis to J2 axis (YK400XG: 225)");
  v.Number("link2_mm", &link2, Unit::kMm, {50, 2000}, "J2 axis to the quill (YK400XG: 175)");
  v.Number("column_height_mm", &column_height, Unit::kMm, {50, 3000}, "mount to the arm plane");
  v.Number("tool_length_mm", &tool_length, Unit::kMm, {10, 1000},
           "arm plane to the finger tips, quill fully up");
  v.Number("z_stroke_mm", &z_stroke, Unit::kMm, {10, 1000}, "quill travel (YK400XG: 150)");
  v.Number("j1_limit_deg", &j1_limit, Unit::kDeg, {10, 180}, "J1 range +/- (YK400XG: 132)");
  v.Number("j2_limit_deg", &j2_limit, Unit::kDeg, {10, 170}, "J2 range +/- (YK400XG: 150)");
  v.Number("j4_limit_deg", &j4_limit, Unit::kDeg, {90, 720}, "wrist range +/- (YK400XG: 360)");
}

yaml::FieldError ScaraModel::Validate() const { return yaml::CheckFields(*this); }

}  // namespace traytwin::control

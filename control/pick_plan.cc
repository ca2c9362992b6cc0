#include "control/pick_plan.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "common/units.h"

namespace traytwin::control {
namespace {

using yaml::Unit;

}  // namespace

const char* ReperceiveName(Reperceive policy) {
  switch (policy) {
    case Reperceive::kOnce:
      return "once";
    case Reperceive::kEveryPick:
      return "every_pick";
    case Reperceive::kAfterFailure:
      return "after_failure";
  }
  return "?";
}

const char* PickOrderName(PickOrderRule rule) {
  return rule == PickOrderRule::kRowMajor ? "row_major" : "clearance_first";
}

void PickOptions::Fields(yaml::FieldVisitor& v) {
  v.Enum("order", &order,
         {PickOrderName(PickOrderRule::kRowMajor), PickOrderName(PickOrderRule::kClearanceFirst)},
         "pick order: row by row, or the grasps with the most room from their neighbours first");
  v.Enum("reperceive", &reperceive,
         {ReperceiveName(Reperceive::kOnce), ReperceiveName(Reperceive::kEveryPick),
          ReperceiveName(Reperceive::kAfterFailure)},
         "when the cell perceives the tray again: once, before every pick, or after a failed pick");
  v.Vector3("dropoff_mm", &dropoff, Unit::kMm, {-5000, 5000},
            "tool point at the release (the drop-off chute), world");
  v.Number("travel_clearance_mm", &travel_clearance, Unit::kMm, {1, 200},
           "transits and the carried part clear the highest part top by this");
  v.Number("floor_clearance_mm", &floor_clearance, Unit::kMm, {0, 50},
           "the pads' bottom stays this far above the tray's top surface");
  v.Number("z_speed_mm_s", &z_speed, Unit::kMmPerS, {1, 3000},
           "tool speed of the descent and the lift");
  v.Number("transit_speed_scale", &transit_speed_scale, Unit::kNone, {0.01, 1},
           "share of the joints' rated speeds used for transits");
  v.Number("dwell_s", &dwell, Unit::kSecond, {0, 5}, "wait after the descent, before closing");
  v.Number("grip_settle_s", &grip_settle, Unit::kSecond, {0, 5},
           "wait after the gripper reaches its force, before lifting");
  v.Number("hold_s", &hold, Unit::kSecond, {0.01, 10},
           "held still after the lift before judging the grasp");
  v.Number("success_margin_mm", &success_margin, Unit::kMm, {0, 500},
           "success: the part's lowest point this far above the tray after the hold ...");
  v.Number("max_slip_mm", &max_slip, Unit::kMm, {0.05, 100},
           "... and it slid less than this in the pads during the hold (a held part settles about "
           "0.01 mm in the soft pads as the lift stops)");
  v.Number("landing_force_n", &landing_force, Unit::kNone, {0.01, 1000},
           "a pad contact force above this during the descent is a crash, N");
  v.Number("video_fps", &video_fps, Unit::kNone, {1, 1000},
           "frame rate of the failed-pick videos, simulated time");
}

yaml::FieldError PickOptions::Validate() const { return yaml::CheckFields(*this); }

Segment StillSegment(const std::string& name, SegmentKind kind, const JointPosition& q,
                     double duration, bool contact_phase) {
  Segment s;
  s.name = name;
  s.kind = kind;
  s.move.from = s.move.to = q;
  for (int j = 0; j < 4; ++j) s.move.joints[j].start = AsArray(q)[j];
  s.move.duration = s.duration = duration;
  for (auto& p : s.move.joints) p.duration = duration;
  s.contact_phase = contact_phase;
  return s;
}

Segment MoveSegment(const std::string& name, const JointPosition& from, const JointPosition& to,
                    const JointLimits& limits, double speed_scale, bool contact_phase) {
  Segment s;
  s.name = name;
  s.kind = SegmentKind::kMove;
  s.move = PlanMove(from, to, limits, speed_scale);
  s.duration = s.move.duration;
  s.contact_phase = contact_phase;
  return s;
}

JointLimits VerticalLimits(const JointLimits& limits, const PickOptions& options) {
  JointLimits z = limits;
  z.speed[2] = std::min(limits.speed[2], options.z_speed);
  return z;
}

JointPosition PickPlan::End() const { return segments.empty() ? grasp_q : segments.back().move.to; }

double PickPlan::ContactPhaseTime() const {
  double t = 0;
  for (const Segment& s : segments) t += s.contact_phase ? s.duration : 0;
  return t;
}

std::string CheckMove(const ScaraModel& model, const JointLimits& limits, const JointMove& move) {
  const double bound[4] = {model.j1_limit, model.j2_limit, model.z_stroke, model.j4_limit};
  const char* names[4] = {"J1", "J2", "J3", "J4"};
  const auto from = AsArray(move.from), to = AsArray(move.to);
  for (int j = 0; j < 4; ++j) {
    const double lo = j == 2 ? 0.0 : -bound[j];
    for (double q : {from[j], to[j]}) {
      if (!std::isfinite(q) || q < lo - 1e-9 || q > bound[j] + 1e-9) {
        char buf[96];
        std::snprintf(buf, sizeof buf, "%s would be %.4g, outside [%.4g, %.4g]", names[j], q, lo,
                      bound[j]);
        return buf;
      }
    }
    const JointProfile& p = move.joints[j];
    if (p.cruise > limits.speed[j] * (1 + 1e-9) || p.accel > limits.accel[j] * (1 + 1e-9)) {
      char buf[96];
      std::snprintf(buf, sizeof buf,
                    "%s would move at %.4g with acceleration %.4g, beyond its limits", names[j],
                    p.cruise, p.accel);
      return buf;
    }
  }
  // a straight line in joint space between two positions within a box stays within it
  return "";
}

namespace {

// Inputs built in code that their Validate refuses are the caller's error, not a plan's failure.
void DemandValidInputs(const ScaraModel& model, const JointLimits& limits,
                       const PickOptions& options, const PickCell& cell) {
  yaml::ThrowIfInvalid(model.Validate(), "ScaraModel");
  yaml::ThrowIfInvalid(limits.Validate(), "JointLimits");
  yaml::ThrowIfInvalid(options.Validate(), "PickOptions");
  yaml::ThrowIfInvalid(cell.gripper.Validate(), "PickCell.gripper");
  if (!(cell.closing_speed > 0)) {
    throw std::invalid_argument("PickCell: closing_speed " +
                                yaml::FormatNumber(cell.closing_speed) +
                                " m/s; allowed > 0 (the scene's gripper.closing_speed_mm_s)");
  }
}

// Where the pick passes, as joint positions.
struct PickStops {
  JointPosition from, approach, grasp, lifted, over_drop;
};

// The eight segments through `stops`, each checked against the joints' limits: ok, or the
// reason of the first that breaks one and no segments.
void AddSegments(const ScaraModel& model, const JointLimits& limits, const PickOptions& options,
                 const PickCell& cell, const PickStops& q, PickPlan* plan) {
  // vertical moves at the pick speed: J3 alone, its speed limited to z_speed
  const JointLimits z_limits = VerticalLimits(limits, options);
  const double close_time = 0.5 * cell.gripper.opening / cell.closing_speed;
  const double scale = options.transit_speed_scale;
  std::vector<Segment>& segments = plan->segments;
  segments.push_back(MoveSegment("transit", q.from, q.approach, limits, scale, false));
  segments.push_back(MoveSegment("descend", q.approach, q.grasp, z_limits, 1.0, true));
  segments.push_back(StillSegment("dwell", SegmentKind::kWait, q.grasp, options.dwell, true));
  segments.push_back(
      StillSegment("close", SegmentKind::kClose, q.grasp, close_time + options.grip_settle, true));
  segments.push_back(MoveSegment("lift", q.grasp, q.lifted, z_limits, 1.0, true));
  segments.push_back(StillSegment("hold", SegmentKind::kWait, q.lifted, options.hold, true));
  segments.push_back(MoveSegment("transfer", q.lifted, q.over_drop, limits, scale, false));
  segments.push_back(StillSegment("release", SegmentKind::kOpen, q.over_drop, close_time, false));
  for (const Segment& s : segments) {
    const std::string why = CheckMove(model, limits, s.move);
    if (!why.empty()) {
      plan->reason = s.name + ": " + why;
      segments.clear();
      return;
    }
    plan->cycle_time += s.duration;
  }
  plan->ok = true;
}

}  // namespace

PickPlan PlanPick(const ScaraModel& model, const JointLimits& limits, const PickOptions& options,
                  const PickCell& cell, const PickTarget& target, const JointPosition& from) {
  DemandValidInputs(model, limits, options, cell);
  PickPlan plan;
  if (!target.grasp_W.allFinite() || !std::isfinite(target.yaw)) {
    plan.reason = "the grasp is not finite";
    return plan;
  }
  // heights of the tool point (finger tips)
  double tool_z = target.grasp_W.z() - 0.5 * cell.gripper.pad_height;
  const double floor_z = cell.tray_top_z + options.floor_clearance;
  if (tool_z < floor_z) {
    plan.raised_by = floor_z - tool_z;
    tool_z = floor_z;
  }
  plan.tool_grasp_z = tool_z;
  const double clear_z = std::max(cell.highest_top_z, cell.tray_top_z) + options.travel_clearance;
  const double travel_z = std::max(clear_z, tool_z);
  // the carried part's lowest point clears the tops as well
  const double part_bottom_below_tool = target.part_below_grasp - (target.grasp_W.z() - tool_z);
  const double carry_z = std::max(travel_z, clear_z + part_bottom_below_tool);

  auto Solve = [&](const char* what, const Eigen::Vector3d& p, double yaw,
                   const JointPosition& seed, JointPosition* q) {
    ToolPose pose;
    pose.p_W = p;
    pose.yaw = yaw;
    const IkResult ik = InverseKinematics(model, pose, seed);
    if (!ik.ok) {
      plan.reason = std::string(what) + ": " + ik.reason;
      return false;
    }
    *q = ik.q;
    return true;
  };
  // the jaws are symmetric: of the two senses of the closing direction, the one nearer the
  // wrist's current angle
  const Eigen::Vector3d above(target.grasp_W.x(), target.grasp_W.y(), travel_z);
  JointPosition approach;
  bool found = false;
  std::string first_reason;
  for (double yaw : {target.yaw, target.yaw + kPi}) {
    JointPosition q;
    if (!Solve("above the grasp", above, yaw, from, &q)) {
      if (first_reason.empty()) first_reason = plan.reason;
      continue;
    }
    if (!found || std::fabs(q.j4 - from.j4) < std::fabs(approach.j4 - from.j4)) approach = q;
    found = true;
  }
  if (!found) {
    plan.reason = first_reason;
    return plan;
  }
  plan.reason.clear();
  const double yaw = ForwardKinematics(model, approach).yaw;
  JointPosition grasp, lifted;
  if (!Solve("at the grasp", {target.grasp_W.x(), target.grasp_W.y(), tool_z}, yaw, approach,
             &grasp) ||
      !Solve("lifting", {target.grasp_W.x(), target.grasp_W.y(), carry_z}, yaw, grasp, &lifted)) {
    return plan;
  }
  const Eigen::Vector3d drop(options.dropoff.x(), options.dropoff.y(),
                             std::max(carry_z, options.dropoff.z()));
  JointPosition over_drop;
  if (!Solve("at the drop-off", drop, yaw, lifted, &over_drop)) return plan;
  plan.grasp_q = grasp;
  AddSegments(model, limits, options, cell, {from, approach, grasp, lifted, over_drop}, &plan);
  return plan;
}

}  // namespace traytwin::control

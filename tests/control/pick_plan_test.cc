#include "control/pick_plan.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "tests/control/yk400xg.h"

namespace traytwin::control {
namespace {

PickCell Cell() {
  PickCell c;
  c.tray_top_z = 0.0;
  c.highest_top_z = 0.010;
  c.closing_speed = 0.1;
  return c;
}

PickTarget Target(double x, double y, double z, double yaw) {
  PickTarget t;
  t.grasp_W = {x, y, z};
  t.yaw = yaw;
  t.part_below_grasp = 0.008;
  return t;
}

const JointPosition kPark{120 * kRadPerDeg, 150 * kRadPerDeg, 0, 0};

TEST(PickPlan, APlanIsRefusedForAnArmAGripperOrOptionsOutsideTheirRanges) {
  const PickTarget target = Target(0.01, 0.03, 0.009, 0.4);
  ScaraModel flat = Yk400xg();
  flat.z_stroke = 0;
  EXPECT_THROW(PlanPick(flat, JointLimits{}, PickOptions{}, Cell(), target, kPark),
               std::invalid_argument);
  JointLimits still;
  still.speed[0] = 0;
  EXPECT_THROW(PlanPick(Yk400xg(), still, PickOptions{}, Cell(), target, kPark),
               std::invalid_argument);
  PickOptions rushed;
  rushed.transit_speed_scale = 2;  // past the joints' rated speeds
  EXPECT_THROW(PlanPick(Yk400xg(), JointLimits{}, rushed, Cell(), target, kPark),
               std::invalid_argument);
  PickCell stuck = Cell();
  stuck.closing_speed = 0;
  EXPECT_THROW(PlanPick(Yk400xg(), JointLimits{}, PickOptions{}, stuck, target, kPark),
               std::invalid_argument);
  PickCell shut = Cell();
  shut.gripper.opening = 0;
  EXPECT_THROW(PlanPick(Yk400xg(), JointLimits{}, PickOptions{}, shut, target, kPark),
               std::invalid_argument);
  EXPECT_TRUE(PlanPick(Yk400xg(), JointLimits{}, PickOptions{}, Cell(), target, kPark).ok);
}

TEST(PickPlan, SegmentsAreContinuousWithinLimitsAndGraspWhereAsked) {
  const ScaraModel model = Yk400xg();
  const JointLimits limits;
  const PickOptions options;
  const PickCell cell = Cell();
  const PickTarget target = Target(0.01, 0.03, 0.009, 0.4);
  const PickPlan plan = PlanPick(model, limits, options, cell, target, kPark);
  ASSERT_TRUE(plan.ok) << plan.reason;
  const char* names[] = {"transit", "descend", "dwell",    "close",
                         "lift",    "hold",    "transfer", "release"};
  ASSERT_EQ(plan.segments.size(), 8u);
  double total = 0, contact = 0;
  for (size_t i = 0; i < plan.segments.size(); ++i) {
    const Segment& s = plan.segments[i];
    EXPECT_EQ(s.name, names[i]);
    EXPECT_EQ(CheckMove(model, limits, s.move), "") << s.name;
    EXPECT_GE(s.duration, 0.0);
    const auto from = AsArray(s.move.from);
    const auto start = AsArray(i == 0 ? kPark : plan.segments[i - 1].move.to);
    for (int j = 0; j < 4; ++j)
      EXPECT_NEAR(from[j], start[j], 1e-12) << s.name << " starts where the last ended";
    total += s.duration;
    if (s.contact_phase) contact += s.duration;
    // descend and lift are vertical: J3 alone
    if (s.name == "descend" || s.name == "lift") {
      EXPECT_EQ(s.move.from.j1, s.move.to.j1);
      EXPECT_EQ(s.move.from.j2, s.move.to.j2);
      EXPECT_EQ(s.move.from.j4, s.move.to.j4);
      EXPECT_LE(std::fabs(s.move.joints[2].cruise), options.z_speed * (1 + 1e-9));
    }
  }
  EXPECT_NEAR(plan.cycle_time, total, 1e-12);
  EXPECT_NEAR(plan.ContactPhaseTime(), contact, 1e-12);
  EXPECT_TRUE(plan.segments[1].contact_phase && plan.segments[5].contact_phase);
  EXPECT_FALSE(plan.segments[0].contact_phase || plan.segments[6].contact_phase);

  // at the grasp the pads' centre is on the grasp point, closing along the yaw (either sense)
  const ToolPose at = ForwardKinematics(model, plan.grasp_q);
  EXPECT_LT(
      (at.p_W - (target.grasp_W - Eigen::Vector3d(0, 0, 0.5 * cell.gripper.pad_height))).norm(),
      1e-9);
  EXPECT_LT(std::fabs(std::sin(at.yaw - target.yaw)), 1e-9);
  EXPECT_EQ(plan.raised_by, 0.0);

  // carried, the part's lowest point clears the highest part top by the travel clearance
  const ToolPose lifted = ForwardKinematics(model, plan.segments[4].move.to);
  const double part_bottom =
      lifted.p_W.z() + 0.5 * cell.gripper.pad_height - target.part_below_grasp;
  EXPECT_GE(part_bottom, cell.highest_top_z + options.travel_clearance - 1e-9);
  // released over the drop-off
  const ToolPose release = ForwardKinematics(model, plan.End());
  EXPECT_LT((release.p_W.head<2>() - options.dropoff.head<2>()).norm(), 1e-9);
}

TEST(PickPlan, TheWristTakesTheNearerSenseOfTheClosingDirection) {
  const ScaraModel model = Yk400xg();
  const PickCell cell = Cell();
  const PickPlan a = PlanPick(model, {}, {}, cell, Target(0.0, 0.0, 0.009, 0.3), kPark);
  const PickPlan b = PlanPick(model, {}, {}, cell, Target(0.0, 0.0, 0.009, 0.3 + M_PI), kPark);
  ASSERT_TRUE(a.ok && b.ok);
  EXPECT_NEAR(a.grasp_q.j4, b.grasp_q.j4, 1e-9);
  // and the turn is at most a quarter turn plus whatever J1 and J2 contribute
  EXPECT_LE(std::fabs(a.grasp_q.j4 - kPark.j4), M_PI);
}

TEST(PickPlan, AGraspTooLowIsRaisedToKeepThePadsOffTheTray) {
  const PickOptions options;
  const PickCell cell = Cell();
  // the pads would reach 4 mm below the tray's top
  const PickPlan plan = PlanPick(Yk400xg(), {}, options, cell, Target(0.0, 0.0, 0.002, 0.0), kPark);
  ASSERT_TRUE(plan.ok) << plan.reason;
  EXPECT_NEAR(plan.tool_grasp_z, cell.tray_top_z + options.floor_clearance, 1e-12);
  EXPECT_NEAR(plan.raised_by, 0.005, 1e-12);
}

TEST(PickPlan, RefusesWhatTheArmCannotReachWithTheWaypointThatFails) {
  const ScaraModel model = Yk400xg();
  const PickCell cell = Cell();
  PickPlan plan = PlanPick(model, {}, {}, cell, Target(0.3, 0.0, 0.009, 0.0), kPark);
  EXPECT_FALSE(plan.ok);
  EXPECT_TRUE(plan.segments.empty());
  EXPECT_EQ(plan.reason.rfind("above the grasp: ", 0), 0u) << plan.reason;
  EXPECT_NE(plan.reason.find("from the J1 axis"), std::string::npos) << plan.reason;

  PickOptions far_drop;
  far_drop.dropoff = {1.0, 1.0, 0.06};
  plan = PlanPick(model, {}, far_drop, cell, Target(0.0, 0.0, 0.009, 0.0), kPark);
  EXPECT_FALSE(plan.ok);
  EXPECT_EQ(plan.reason.rfind("at the drop-off: ", 0), 0u) << plan.reason;

  // a grasp below the Z stroke that the floor clearance cannot rescue: a tray below the arm
  PickCell deep = cell;
  deep.tray_top_z = -0.05;
  deep.highest_top_z = 0.0;
  plan = PlanPick(model, {}, {}, deep, Target(0.0, 0.0, -0.04, 0.0), kPark);
  EXPECT_FALSE(plan.ok);
  EXPECT_EQ(plan.reason.rfind("at the grasp: ", 0), 0u) << plan.reason;

  plan = PlanPick(model, {}, {}, cell, Target(NAN, 0.0, 0.009, 0.0), kPark);
  EXPECT_FALSE(plan.ok);
  EXPECT_NE(plan.reason.find("not finite"), std::string::npos);
}

TEST(PickPlan, CheckMoveNamesTheJointAndTheLimitItBreaks) {
  const ScaraModel model = Yk400xg();
  const JointLimits limits;
  JointLimits fast = limits;
  for (double& s : fast.speed) s *= 2;
  const JointPosition a{0.0, 0.0, 0.0, 0.0}, b{1.5, 0.0, 0.0, 0.0};
  EXPECT_EQ(CheckMove(model, limits, PlanMove(a, b, limits)), "");
  const std::string speed = CheckMove(model, limits, PlanMove(a, b, fast));
  EXPECT_EQ(speed.rfind("J1 would move at", 0), 0u) << speed;
  const JointPosition beyond{2.5, 0.0, 0.0, 0.0};
  const std::string range = CheckMove(model, limits, PlanMove(a, beyond, limits));
  EXPECT_EQ(range.rfind("J1 would be 2.5", 0), 0u) << range;
  const JointPosition below{0.0, 0.0, -0.01, 0.0};
  EXPECT_EQ(CheckMove(model, limits, PlanMove(a, below, limits)).rfind("J3 would be", 0), 0u);
}

}  // namespace
}  // namespace traytwin::control

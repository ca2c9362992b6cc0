#include "control/scara_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <regex>

#include "common/rng.h"
#include "tests/control/yk400xg.h"

namespace traytwin::control {
namespace {

TEST(Scara, ForwardOfInverseReturnsTheTargetOverTheWorkspace) {
  const ScaraModel m = Yk400xg();
  Rng rng(5);
  int reached = 0;
  for (int i = 0; i < 5000; ++i) {
    // random joint positions within the limits give reachable targets
    JointPosition q{rng.Uniform(-m.j1_limit, m.j1_limit), rng.Uniform(-m.j2_limit, m.j2_limit),
                    rng.Uniform(0, m.z_stroke), rng.Uniform(-m.j4_limit, m.j4_limit)};
    const ToolPose target = ForwardKinematics(m, q);
    const IkResult ik = InverseKinematics(m, target, q);
    ASSERT_TRUE(ik.ok) << ik.reason;
    const ToolPose back = ForwardKinematics(m, ik.q);
    EXPECT_LT((back.p_W - target.p_W).norm(), 1e-9);
    EXPECT_LT(std::fabs(WrapAngle(back.yaw - target.yaw)), 1e-9);
    EXPECT_LE(std::fabs(ik.q.j1), m.j1_limit);
    EXPECT_LE(std::fabs(ik.q.j2), m.j2_limit);
    EXPECT_LE(std::fabs(ik.q.j4), m.j4_limit);
    EXPECT_GE(ik.q.j3, 0.0);
    EXPECT_LE(ik.q.j3, m.z_stroke);
    ++reached;
  }
  EXPECT_EQ(reached, 5000);
}

TEST(Scara, PicksTheElbowNearerTheSeed) {
  const ScaraModel m = Yk400xg();
  const JointPosition righty{0.2, 0.9, 0.05, 0.0};
  const ToolPose target = ForwardKinematics(m, righty);
  const IkResult near_righty = InverseKinematics(m, target, righty);
  ASSERT_TRUE(near_righty.ok);
  EXPECT_NEAR(near_righty.q.j2, 0.9, 1e-9);
  JointPosition lefty_seed = righty;
  lefty_seed.j2 = -0.9;
  lefty_seed.j1 = 1.4;
  const IkResult near_lefty = InverseKinematics(m, target, lefty_seed);
  ASSERT_TRUE(near_lefty.ok);
  EXPECT_NEAR(near_lefty.q.j2, -0.9, 1e-9);
}

TEST(Scara, RefusesTargetsOutOfReachWithAReason) {
  const ScaraModel m = Yk400xg();
  ToolPose far;
  far.p_W = m.base_position + Eigen::Vector3d(0.45, 0, m.column_height - m.tool_length);
  IkResult ik = InverseKinematics(m, far);
  EXPECT_FALSE(ik.ok);
  EXPECT_TRUE(std::regex_search(
      ik.reason,
      std::regex(R"(450\.0 mm from the J1 axis; the arm reaches 50\.0 mm to 400\.0 mm)")))
      << ik.reason;

  ToolPose low = far;
  low.p_W = m.base_position + Eigen::Vector3d(0.3, 0, m.column_height - m.tool_length - 0.2);
  ik = InverseKinematics(m, low);
  EXPECT_FALSE(ik.ok);
  EXPECT_TRUE(std::regex_search(ik.reason, std::regex("outside the Z stroke"))) << ik.reason;

  // straight behind the base: J1 would need +-180 deg
  ToolPose behind = far;
  behind.p_W = m.base_position + Eigen::AngleAxisd(m.base_yaw, Eigen::Vector3d::UnitZ()) *
                                     Eigen::Vector3d(-0.39, 0, m.column_height - m.tool_length);
  ik = InverseKinematics(m, behind);
  EXPECT_FALSE(ik.ok);
  EXPECT_TRUE(
      std::regex_search(ik.reason, std::regex("J1 would be .* beyond its limit of 132\\.0 deg")))
      << ik.reason;

  ToolPose nan = far;
  nan.yaw = NAN;
  EXPECT_FALSE(InverseKinematics(m, nan).ok);
}

// A default-constructed arm is a usable one: a point in the middle of its workspace is reached
// within the limits, and the limits the field list allows hold for it.
TEST(Scara, TheDefaultArmIsValidAndReachesItsWorkspace) {
  const ScaraModel m;
  EXPECT_FALSE(m.Validate()) << m.Validate().Message();
  ToolPose mid;
  mid.p_W = Eigen::Vector3d(0.3, 0.1, m.ToolTopZ() - 0.5 * m.z_stroke);
  mid.yaw = 0.5;
  const IkResult ik = InverseKinematics(m, mid);
  ASSERT_TRUE(ik.ok) << ik.reason;
  EXPECT_LT((ForwardKinematics(m, ik.q).p_W - mid.p_W).norm(), 1e-9);
}

TEST(Scara, AnArmBuiltInCodeIsCheckedAgainstTheSceneKeysRanges) {
  ScaraModel m;
  m.link1 = 0;
  EXPECT_EQ(m.Validate().Message(), "link1_mm: 0 is out of range; allowed [50, 2000] mm");
  m.link1 = 0.225;
  m.j4_limit = 0;
  EXPECT_EQ(m.Validate().key, "j4_limit_deg");
}

}  // namespace
}  // namespace traytwin::control

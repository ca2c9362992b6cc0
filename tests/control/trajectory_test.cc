#include "control/trajectory.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "common/rng.h"
#include "control/pick_plan.h"
#include "tests/control/yk400xg.h"

namespace traytwin::control {
namespace {

JointPosition RandomPosition(Rng& rng) {
  return {rng.Uniform(-2.0, 2.0), rng.Uniform(-2.5, 2.5), rng.Uniform(0.0, 0.15),
          rng.Uniform(-6.0, 6.0)};
}

// The shortest time one joint alone needs for distance d.
double SingleJointTime(double d, double v, double a) {
  return d <= v * v / a ? 2 * std::sqrt(d / a) : d / v + v / a;
}

TEST(Trajectory, MovesStartAndEndAtRestOnTheirEndpoints) {
  Rng rng(3);
  const JointLimits limits;
  for (int i = 0; i < 200; ++i) {
    const JointPosition a = RandomPosition(rng), b = RandomPosition(rng);
    const JointMove m = PlanMove(a, b, limits);
    ASSERT_GT(m.duration, 0.0);
    const auto qa = AsArray(m.PositionAt(0)), qb = AsArray(m.PositionAt(m.duration));
    const auto va = AsArray(m.VelocityAt(0)), vb = AsArray(m.VelocityAt(m.duration));
    for (int j = 0; j < 4; ++j) {
      EXPECT_NEAR(qa[j], AsArray(a)[j], 1e-12);
      EXPECT_NEAR(qb[j], AsArray(b)[j], 1e-9);
      EXPECT_EQ(va[j], 0.0);
      EXPECT_EQ(vb[j], 0.0);
    }
  }
}

TEST(Trajectory, StaysWithinSpeedAndAccelerationLimitsAndIsAsFastAsTheSlowestJoint) {
  Rng rng(4);
  const JointLimits limits;
  for (double scale : {1.0, 0.3}) {
    for (int i = 0; i < 200; ++i) {
      const JointPosition a = RandomPosition(rng), b = RandomPosition(rng);
      const JointMove m = PlanMove(a, b, limits, scale);
      // sampled by finite differences, not read back from the profile
      const int n = 400;
      const double dt = m.duration / n;
      std::array<double, 4> peak_v{}, peak_a{};
      for (int k = 1; k < n; ++k) {
        const auto q0 = AsArray(m.PositionAt((k - 1) * dt)), q1 = AsArray(m.PositionAt(k * dt)),
                   q2 = AsArray(m.PositionAt((k + 1) * dt));
        for (int j = 0; j < 4; ++j) {
          peak_v[j] = std::max(peak_v[j], std::fabs(q2[j] - q0[j]) / (2 * dt));
          peak_a[j] = std::max(peak_a[j], std::fabs(q2[j] - 2 * q1[j] + q0[j]) / (dt * dt));
        }
      }
      double slowest = 0;
      for (int j = 0; j < 4; ++j) {
        EXPECT_LE(peak_v[j], scale * limits.speed[j] * 1.001) << "joint " << j;
        // a difference quotient straddling a ramp's end underestimates; never overestimates
        EXPECT_LE(peak_a[j], limits.accel[j] * 1.001) << "joint " << j;
        slowest = std::max(slowest, SingleJointTime(std::fabs(AsArray(b)[j] - AsArray(a)[j]),
                                                    scale * limits.speed[j], limits.accel[j]));
      }
      // it can never beat the slowest joint alone; moving all joints along one line costs at
      // most the cruise time of the joint that binds the speed plus the ramp time of the one
      // that binds the acceleration, each no longer than the slowest joint's time
      EXPECT_GE(m.duration, slowest * (1 - 1e-9));
      EXPECT_LE(m.duration, 2 * slowest);
      EXPECT_EQ(CheckMove(Yk400xg(), limits, m), "");
    }
  }
}

TEST(Trajectory, AllJointsMoveAlongOneLineInJointSpace) {
  Rng rng(5);
  const JointLimits limits;
  for (int i = 0; i < 100; ++i) {
    const JointPosition a = RandomPosition(rng), b = RandomPosition(rng);
    const JointMove m = PlanMove(a, b, limits);
    const auto qa = AsArray(a), qb = AsArray(b);
    for (double f : {0.1, 0.37, 0.5, 0.81}) {
      const auto q = AsArray(m.PositionAt(f * m.duration));
      const double s0 = (q[0] - qa[0]) / (qb[0] - qa[0]);
      for (int j = 1; j < 4; ++j) EXPECT_NEAR((q[j] - qa[j]) / (qb[j] - qa[j]), s0, 1e-9);
    }
  }
}

TEST(Trajectory, AMoveOfOneJointLeavesTheOthersStill) {
  const JointPosition a{0.3, -0.4, 0.02, 1.0};
  JointPosition b = a;
  b.j3 = 0.09;
  const JointMove m = PlanMove(a, b, JointLimits{});
  // J3 alone, 70 mm at 6 m/s^2: too short to reach 1.1 m/s (that takes 202 mm), a triangle
  EXPECT_NEAR(m.duration, 2 * std::sqrt(0.07 / 6.0), 1e-12);
  EXPECT_NEAR(m.joints[2].cruise, std::sqrt(0.07 * 6.0), 1e-12);
  for (double t = 0; t <= m.duration; t += 0.01) {
    const JointPosition q = m.PositionAt(t);
    EXPECT_EQ(q.j1, a.j1);
    EXPECT_EQ(q.j2, a.j2);
    EXPECT_EQ(q.j4, a.j4);
  }
  EXPECT_EQ(PlanMove(a, a, JointLimits{}).duration, 0.0);
}

}  // namespace
}  // namespace traytwin::control

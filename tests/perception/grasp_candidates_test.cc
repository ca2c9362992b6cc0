// The grasp search: candidate closing directions scored against the neighbours the frame shows.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "common/units.h"
#include "perception/grasp.h"

namespace traytwin::perception {
namespace {

constexpr double kMm = 1e-3;
const PartDims kPart{0.005, 0.030};
const GripperShape kGripper{0.017, 0.012, 0.003, 0.008};
const Eigen::Vector3d kUp = Eigen::Vector3d::UnitZ();
const Eigen::Vector3d kDiagonal = Eigen::Vector3d(1, 1, 0).normalized();
// the part's frame at its centre: half of it (15 mm) stands above the tray's top at z = 0
const Eigen::Isometry3d kUpright = Eigen::Isometry3d::Identity();
// a pose known to 0.2 mm: each jaw needs 3 of those and the landing tolerance
constexpr double kSigma = 0.2 * kMm;
const JawNeed kJawNeed = [](const Eigen::Vector3d&, const Eigen::Vector3d&) {
  return 3 * kSigma + 0.15 * kMm;
};
const GraspSigma kSigmaAt = [](const Eigen::Vector3d&) { return kSigma; };

// An upright neighbour standing in the hole centred at (x, y), its axis through the tray.
GraspObstacles::Part Neighbour(double x, double y, double sigma = kSigma) {
  GraspObstacles::Part n;
  n.bottom_W = {x, y, -0.015};
  n.top_W = {x, y, 0.015};
  n.radius = kPart.radius;
  n.sigma = sigma;
  return n;
}

// The grasp closing along `closing` at the upright part's grasp point.
Grasp ClosingAlong(const Eigen::Vector3d& closing) {
  Grasp g;
  g.p_W = Eigen::Vector3d(0, 0, 0.015 - 0.006);
  g.closing_W = closing.normalized();
  return g;
}

TEST(PadClearance, IsTheDistanceFromThePadsSweptVolume) {
  const Grasp g = ClosingAlong(Eigen::Vector3d::UnitX());
  // the right pad spans 8.5-11.5 mm along the closing direction, 4 mm either side across it,
  // from 6 mm below the grasp point (3 mm above the tray) upward
  EXPECT_NEAR(PadClearance(g, kGripper, kUp, Eigen::Vector3d(0.015, 0, 0.010)), 3.5 * kMm, 1e-12);
  EXPECT_NEAR(PadClearance(g, kGripper, kUp, Eigen::Vector3d(0.010, 0.006, 0.050)), 2.0 * kMm,
              1e-12);
  EXPECT_NEAR(PadClearance(g, kGripper, kUp, Eigen::Vector3d(-0.010, 0, 0.001)), 2.0 * kMm,
              1e-12);  // under a pad
  EXPECT_NEAR(PadClearance(g, kGripper, kUp, Eigen::Vector3d(0.011, 0, 0.010)), -0.5 * kMm,
              1e-12);  // inside
  // a cylinder: its axis's distance less its radius, the nearest point of the axis counting
  const GraspObstacles::Part n = Neighbour(0.020, 0);
  EXPECT_NEAR(PadClearance(g, kGripper, kUp, n.bottom_W, n.top_W, n.radius), 3.5 * kMm, 1e-12);
  // leaning 10 deg towards the gripper about its bottom: its top comes 5.2 mm nearer
  const Eigen::Vector3d top = n.bottom_W + 0.030 * Eigen::Vector3d(-std::sin(10 * kRadPerDeg), 0,
                                                                   std::cos(10 * kRadPerDeg));
  EXPECT_NEAR(PadClearance(g, kGripper, kUp, n.bottom_W, top, n.radius),
              3.5 * kMm - 0.030 * std::sin(10 * kRadPerDeg), 0.3 * kMm);
}

// A tray at 20 mm pitch around the part. The neighbour in the next hole along x stands 2 mm
// off its hole's centre (the play of a 10 mm part in a 14 mm hole) and leans 12 deg towards the
// part, its top coming within reach of a pad closing along the tray's diagonal.
GraspObstacles TightTrayWithALeaningNeighbour() {
  GraspObstacles o;
  for (const auto& [x, y] : std::vector<std::pair<double, double>>{{-0.02, 0},
                                                                   {0, 0.02},
                                                                   {0, -0.02},
                                                                   {0.02, 0.02},
                                                                   {-0.02, -0.02},
                                                                   {0.02, -0.02},
                                                                   {-0.02, 0.02}}) {
    o.parts.push_back(Neighbour(x, y));
  }
  GraspObstacles::Part leaning = Neighbour(0.018, 0);
  leaning.top_W = leaning.bottom_W +
                  0.030 * Eigen::Vector3d(-std::sin(12 * kRadPerDeg), 0, std::cos(12 * kRadPerDeg));
  o.parts.push_back(leaning);
  return o;
}

TEST(GraspSearch, ChoosesAYawClearOfANeighbourLeaningTowardsThePart) {
  const GraspObstacles o = TightTrayWithALeaningNeighbour();
  const GraspChoice choice = ChooseGrasp(kUpright, kPart, kGripper, kUp, kDiagonal, GraspOptions{},
                                         kJawNeed, kSigmaAt, o, {});
  ASSERT_TRUE(choice.feasible) << choice.reason;
  EXPECT_EQ(choice.candidates, 37);  // 36 over the half circle and the rule's
  EXPECT_GT(choice.clear, 0);
  EXPECT_LT(choice.clear, choice.candidates);
  EXPECT_TRUE(choice.grasp.fits);
  // the chosen pads keep clear of every neighbour by what the two poses' uncertainty needs
  const double need = 3 * std::hypot(kSigma, kSigma) + 0.15 * kMm;
  EXPECT_NEAR(choice.clearance_needed, need, 1e-12);
  for (const auto& n : o.parts) {
    EXPECT_GE(PadClearance(choice.grasp, kGripper, kUp, n.bottom_W, n.top_W, n.radius), need);
  }
  // the rule's yaw, along the tray's diagonal, would bring a pad onto the leaning neighbour
  const Grasp rule = PlanGrasp(kUpright, kPart, kGripper, kUp, kDiagonal, GraspOptions{},
                               kJawNeed(Eigen::Vector3d::Zero(), kDiagonal));
  const auto& leaning = o.parts.back();
  EXPECT_LT(PadClearance(rule, kGripper, kUp, leaning.bottom_W, leaning.top_W, leaning.radius),
            0.0);
  // and no other candidate passes farther from its nearest neighbour than the chosen one
  for (int k = 0; k < 180; ++k) {
    const Grasp g =
        ClosingAlong(Eigen::Vector3d(std::cos(k * kRadPerDeg), std::sin(k * kRadPerDeg), 0));
    double nearest = INFINITY;
    for (const auto& n : o.parts)
      nearest = std::min(nearest, PadClearance(g, kGripper, kUp, n.bottom_W, n.top_W, n.radius));
    // the search's 5 deg steps: within what a 2.5 deg turn moves a pad's far corner (12.2 mm out)
    EXPECT_LE(nearest, choice.clearance + 12.2 * kMm * 2.5 * kRadPerDeg) << k << " deg";
  }
}

TEST(GraspSearch, PointsOfAnUnfittedNeighbourBlockTheRuleAsItsCylinderWould) {
  GraspObstacles o;
  // the samples of the near side of a part standing along the tray's diagonal, 17 mm away
  const Eigen::Vector3d centre = 0.017 * kDiagonal;
  for (int a = -60; a <= 60; a += 10) {
    for (double z = 0.002; z <= 0.015; z += 0.002) {
      const Eigen::Vector3d out = Eigen::AngleAxisd(M_PI + a * kRadPerDeg, kUp) * kDiagonal;
      o.points_W.push_back(centre + kPart.radius * out + Eigen::Vector3d(0, 0, z));
    }
  }
  o.point_sigma = 0.5 * kMm;
  const GraspChoice choice = ChooseGrasp(kUpright, kPart, kGripper, kUp, kDiagonal, GraspOptions{},
                                         kJawNeed, kSigmaAt, o, {});
  ASSERT_TRUE(choice.feasible) << choice.reason;
  EXPECT_LT(std::fabs(choice.grasp.closing_W.dot(kDiagonal)), std::cos(30 * kRadPerDeg));
  // the rule's pads, along the diagonal, would pass within what the poses need of the samples
  const Grasp rule = PlanGrasp(kUpright, kPart, kGripper, kUp, kDiagonal, GraspOptions{},
                               kJawNeed(Eigen::Vector3d::Zero(), kDiagonal));
  double nearest = INFINITY;
  for (const auto& p : o.points_W)
    nearest = std::min(nearest, PadClearance(rule, kGripper, kUp, p));
  EXPECT_LT(nearest, choice.clearance_needed);
  for (const auto& p : o.points_W)
    EXPECT_GE(PadClearance(choice.grasp, kGripper, kUp, p), choice.clearance_needed);
}

TEST(GraspSearch, AnEnclosedPartHasNoCollisionFreeGrasp) {
  GraspObstacles o;
  // a ring of neighbours 16.5 mm out every 30 deg: every yaw brings a pad within 1 mm of one
  for (int a = 0; a < 360; a += 30) {
    o.parts.push_back(
        Neighbour(0.0165 * std::cos(a * kRadPerDeg), 0.0165 * std::sin(a * kRadPerDeg)));
  }
  const GraspChoice choice = ChooseGrasp(kUpright, kPart, kGripper, kUp, kDiagonal, GraspOptions{},
                                         kJawNeed, kSigmaAt, o, {});
  EXPECT_FALSE(choice.feasible);
  EXPECT_EQ(choice.clear, 0);
  EXPECT_TRUE(choice.grasp.fits);  // the part itself fits between the jaws
  EXPECT_LT(choice.clearance, choice.clearance_needed);
  EXPECT_THAT(choice.reason, ::testing::HasSubstr("none keeps the pads clear of the neighbours"));
  EXPECT_THAT(choice.reason, ::testing::HasSubstr("mm needed"));
}

// Samples standing 5 mm above the tray all round the part, 10 mm from its axis, where every
// closing direction puts a pad: at 6 mm below the top the pads' bottom comes down to 3 mm above
// the tray, onto them. Raised, the pads start higher: the deepest grasp that passes above the
// samples by what they need (three sigma of both and the landing tolerance, 1.0 mm) is taken.
TEST(GraspSearch, WhatStandsLowAroundThePartIsClearedByARaisedGrasp) {
  GraspObstacles o;
  for (int a = 0; a < 360; a += 5)
    o.points_W.emplace_back(0.010 * std::cos(a * kRadPerDeg), 0.010 * std::sin(a * kRadPerDeg),
                            0.005);
  o.point_sigma = kSigma;
  GraspOptions options;  // heights 6, 4, 2 and 0 mm below the top
  ASSERT_THAT(GraspDepths(options),
              ::testing::Pointwise(::testing::DoubleNear(1e-15),
                                   std::vector<double>{0.006, 0.004, 0.002, 0.0}));
  GraspOptions at_the_top = options;  // no range to raise the grasp over: one height
  at_the_top.depth_below_top = 0;
  EXPECT_EQ(GraspDepths(at_the_top), std::vector<double>{0.0});
  const GraspChoice raised =
      ChooseGrasp(kUpright, kPart, kGripper, kUp, kDiagonal, options, kJawNeed, kSigmaAt, o, {});
  ASSERT_TRUE(raised.feasible) << raised.reason;
  // at 4 mm the pads' bottom is level with the samples; at 2 mm it passes 2 mm above them
  EXPECT_NEAR(raised.grasp.depth_below_top, 0.002, 1e-12);
  EXPECT_NEAR(raised.grasp.p_W.z(), 0.015 - 0.002, 1e-12);
  EXPECT_EQ(raised.heights, 3);
  EXPECT_EQ(raised.candidates, 3 * (options.yaw_candidates + 1));
  EXPECT_NEAR(raised.clearance, 0.002, 1e-9);
  EXPECT_GE(raised.clearance, raised.clearance_needed);
  // it looked for obstacles out to the pads' reach, what the samples need and 10 mm
  EXPECT_NEAR(raised.obstacle_reach,
              PadReach(kGripper) + 3 * std::hypot(kSigma, kSigma) + 0.15 * kMm + 0.010, 1e-12);
  // the configured height alone: no collision-free grasp
  options.height_candidates = 1;
  const GraspChoice fixed =
      ChooseGrasp(kUpright, kPart, kGripper, kUp, kDiagonal, options, kJawNeed, kSigmaAt, o, {});
  EXPECT_FALSE(fixed.feasible);
  EXPECT_EQ(fixed.clear, 0);
  EXPECT_THAT(fixed.reason, ::testing::HasSubstr("none keeps the pads clear"));
  // where the configured height is clear, it is kept and no other is tried
  options.height_candidates = 4;
  const GraspChoice open =
      ChooseGrasp(kUpright, kPart, kGripper, kUp, kDiagonal, options, kJawNeed, kSigmaAt, {}, {});
  ASSERT_TRUE(open.feasible);
  EXPECT_EQ(open.heights, 1);
  EXPECT_NEAR(open.grasp.depth_below_top, options.depth_below_top, 1e-12);
}

TEST(GraspSearch, WithNoCandidatesTheRulesYawIsTakenUnchecked) {
  GraspOptions options;
  options.yaw_candidates = 0;
  const GraspObstacles o = TightTrayWithALeaningNeighbour();
  const Eigen::Isometry3d X(
      Eigen::AngleAxisd(8 * kRadPerDeg, Eigen::Vector3d(0.3, 1, 0).normalized()));
  const GraspChoice choice =
      ChooseGrasp(X, kPart, kGripper, kUp, kDiagonal, options, kJawNeed, kSigmaAt, o, {});
  const Grasp rule = PlanGrasp(X, kPart, kGripper, kUp, kDiagonal, options,
                               kJawNeed(Eigen::Vector3d::Zero(), kDiagonal));
  ASSERT_TRUE(choice.feasible);
  EXPECT_EQ(choice.candidates, 1);
  EXPECT_NEAR(choice.grasp.yaw, rule.yaw, 1e-12);
  EXPECT_NEAR(choice.grasp.width, rule.width, 1e-12);
}

TEST(GraspSearch, ALeaningPartWithRoomAroundIsClosedOnAcrossItsLean) {
  // far neighbours: the jaws' room beyond the part decides, which is most across the lean
  GraspObstacles o;
  o.parts.push_back(Neighbour(0.024, 0));
  o.parts.push_back(Neighbour(0, 0.024));
  const Eigen::Isometry3d X(Eigen::AngleAxisd(10 * kRadPerDeg, Eigen::Vector3d(0.6, 0.8, 0)));
  const GraspChoice choice =
      ChooseGrasp(X, kPart, kGripper, kUp, kDiagonal, GraspOptions{}, kJawNeed, kSigmaAt, o, {});
  ASSERT_TRUE(choice.feasible);
  EXPECT_NEAR(choice.grasp.closing_W.dot(X.linear().col(2)), 0.0, 1e-12);
  EXPECT_NEAR(choice.grasp.width, 2 * kPart.radius, 1e-9);
}

TEST(GraspSearch, AnUnreachableYawGivesWayToTheNextBest) {
  const GraspObstacles o = TightTrayWithALeaningNeighbour();
  const GraspChoice best = ChooseGrasp(kUpright, kPart, kGripper, kUp, kDiagonal, GraspOptions{},
                                       kJawNeed, kSigmaAt, o, {});
  ASSERT_TRUE(best.feasible);
  const double refused = best.grasp.yaw;
  const YawReach reach = [&](const Eigen::Vector3d&, double yaw) {
    return std::fabs(yaw - refused) < 1e-9 ? std::string("the wrist cannot turn there")
                                           : std::string();
  };
  const GraspChoice next = ChooseGrasp(kUpright, kPart, kGripper, kUp, kDiagonal, GraspOptions{},
                                       kJawNeed, kSigmaAt, o, reach);
  ASSERT_TRUE(next.feasible);
  EXPECT_GT(std::fabs(next.grasp.yaw - refused), 1e-9);
  EXPECT_LE(next.clearance - next.clearance_needed, best.clearance - best.clearance_needed + 1e-12);
  // nothing reachable: the robot's reason
  const YawReach none = [](const Eigen::Vector3d&, double) {
    return std::string("beyond the arm's reach");
  };
  const GraspChoice out = ChooseGrasp(kUpright, kPart, kGripper, kUp, kDiagonal, GraspOptions{},
                                      kJawNeed, kSigmaAt, o, none);
  EXPECT_FALSE(out.feasible);
  EXPECT_EQ(out.reason, "beyond the arm's reach");
}

}  // namespace
}  // namespace traytwin::perception

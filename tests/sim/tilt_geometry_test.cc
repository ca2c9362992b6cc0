#include "sim/tilt_geometry.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/units.h"

namespace traytwin::sim {
namespace {

const HoleGeometry kHole{0.007, 0.015};
const PartDims kPart{0.005, 0.030};

// Points around the rim of a cap of the part (z_local = +-L/2), in H.
std::vector<Eigen::Vector3d> CapRim(const PartRest& rest, double z_local) {
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < 360; ++i) {
    const double a = i * kRadPerDeg;
    pts.push_back(rest.X_HP *
                  Eigen::Vector3d(kPart.radius * std::cos(a), kPart.radius * std::sin(a), z_local));
  }
  return pts;
}

TEST(TiltGeometry, MaxTiltIsWhereThePartSpansTheHole) {
  const double t = MaxTilt(kHole, kPart);
  EXPECT_NEAR(2 * kHole.radius - kRimGap,
              kHole.depth * std::tan(t) + 2 * kPart.radius * std::cos(t), 1e-12);
  EXPECT_GT(t, 14 * kRadPerDeg);
  EXPECT_LT(t, 16 * kRadPerDeg);
  EXPECT_EQ(MaxTilt({0.005, 0.015}, kPart), 0.0);  // no clearance
  EXPECT_GT(MaxTilt({0.008, 0.015}, kPart), t);    // a wider hole allows more
  EXPECT_GT(MaxTilt({0.007, 0.010}, kPart), t);    // so does a shallower one
}

TEST(TiltGeometry, UprightPartStandsOnTheFloor) {
  const PartRest r = UprightRest(kHole, kPart, {0.001, -0.0005}, 0.3);
  EXPECT_FALSE(r.has_seat);
  EXPECT_NEAR(TiltOf(r.X_HP), 0.0, 1e-12);
  for (const auto& p : CapRim(r, -kPart.length / 2)) EXPECT_NEAR(p.z(), -kHole.depth, 1e-12);
}

TEST(TiltGeometry, TiltedPartRestsOnFloorAndSeatInsideTheHole) {
  for (double tilt_deg : {1.0, 5.0, 10.0, 15.0}) {
    for (double azimuth : {0.0, 1.0, 2.5, 4.0}) {
      SCOPED_TRACE(::testing::Message() << tilt_deg << " deg toward " << azimuth);
      const PartRest r = TiltedRest(kHole, kPart, tilt_deg * kRadPerDeg, azimuth, 0.7);
      EXPECT_NEAR(TiltOf(r.X_HP), tilt_deg * kRadPerDeg, 1e-12);
      ASSERT_TRUE(r.has_seat);
      // the seat's top face: through its centre, normal along its z axis
      const Eigen::Vector3d n = r.seat.X_HS.linear().col(2);
      const Eigen::Vector3d top = r.seat.X_HS * Eigen::Vector3d(0, 0, r.seat.half_size.z());
      double lowest = 1;
      for (const auto& p : CapRim(r, -kPart.length / 2)) {
        EXPECT_NEAR(n.dot(p - top), 0.0, 1e-12);                    // bottom face on the seat
        EXPECT_GE(p.z(), -kHole.depth - 1e-12);                     // never below the floor
        EXPECT_LE(std::hypot(p.x(), p.y()), kHole.radius + 1e-12);  // inside the hole
        lowest = std::min(lowest, p.z());
      }
      // the low corner touches the floor (to the 1-degree sampling of the rim, ~1e-9 m)
      EXPECT_NEAR(lowest, -kHole.depth, 1e-8);
      // the leaning side clears the rim (z = 0) by the gap, at most
      const Eigen::Vector3d a = r.X_HP.linear().col(2);
      double widest = 0;
      for (const auto& p : CapRim(r, -kPart.length / 2)) {
        const double s = -p.z() / a.z();  // along the side line up to the rim height
        const Eigen::Vector3d at_rim = p + s * a;
        widest = std::max(widest, std::hypot(at_rim.x(), at_rim.y()));
      }
      EXPECT_NEAR(widest, kHole.radius - kRimGap, 1e-8);
    }
  }
}

}  // namespace
}  // namespace traytwin::sim

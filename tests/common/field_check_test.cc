// Options built in code are checked against the ranges their field lists give the loader.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

#include "common/gripper_shape.h"
#include "common/units.h"
#include "common/yaml_fields.h"

namespace traytwin::yaml {
namespace {

enum class Side { kLeft, kRight };

struct Arm {
  double reach = 0.2;              // metres, written in mm
  double limit = 132 * kPi / 180;  // radians, written in deg
  std::optional<double> gap;       // auto
  Eigen::Vector3d mount{0, 0, 0};
  Side side = Side::kLeft;
  void Fields(FieldVisitor& v) {
    v.Number("reach_mm", &reach, Unit::kMm, {50, 2000}, "a length");
    v.Number("limit_deg", &limit, Unit::kDeg, {10, 132}, "an angle");
    v.AutoNumber("gap_mm", &gap, Unit::kMm, {0.1, 10}, "a derived length");
    v.Vector3("mount_mm", &mount, Unit::kMm, {-500, 500}, "a point");
    v.Enum("side", &side, {"left", "right"}, "a choice");
  }
};

struct Station {
  Arm arm;
  int count = 3;
  void Fields(FieldVisitor& v) {
    v.Integer("count", &count, {1, 10}, "a count");
    v.Section(
        "arm", [this](FieldVisitor& f) { arm.Fields(f); }, "the arm");
  }
};

TEST(CheckRanges, TheDefaultsAndABoundReachedThroughTheUnitConversionPass) {
  // 132 deg to radians and back reads 132.00000000000003: still within [10, 132]
  EXPECT_FALSE(CheckFields(Station{}));
}

TEST(CheckRanges, AValueOutOfRangeIsNamedByItsDottedKeyInFileUnits) {
  Station c;
  c.arm.reach = 0.01;
  const FieldError e = CheckFields(c, "robot");
  EXPECT_EQ(e.key, "robot.arm.reach_mm");
  EXPECT_EQ(e.why, "10 is out of range; allowed [50, 2000] mm");
  c.arm.reach = 0.2;
  c.arm.limit = 133 * kPi / 180;  // a degree past the bound, far beyond rounding
  EXPECT_EQ(CheckFields(c).Message(), "arm.limit_deg: 133 is out of range; allowed [10, 132] deg");
}

TEST(CheckRanges, NotANumberAutoVectorsAndChoicesAreChecked) {
  Station c;
  c.arm.gap = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(CheckFields(c).key, "arm.gap_mm");
  c.arm.gap = 0.002;
  EXPECT_FALSE(CheckFields(c));
  c.arm.mount.y() = 0.6;
  EXPECT_EQ(CheckFields(c).key, "arm.mount_mm[1]");
  c.arm.mount.y() = 0;
  c.arm.side = static_cast<Side>(2);
  EXPECT_EQ(CheckFields(c).Message(), "arm.side: value 2 names no choice; allowed: left, right");
  c.arm.side = Side::kRight;
  c.count = 0;
  EXPECT_EQ(CheckFields(c).key, "count");
}

TEST(CheckRanges, ThrowIfInvalidNamesTheStructAndTheKey) {
  GripperShape g;
  EXPECT_NO_THROW(ThrowIfInvalid(g.Validate(), "GripperShape"));
  g.opening = 0;
  try {
    ThrowIfInvalid(g.Validate(), "GripperShape");
    FAIL() << "a closed gripper was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "GripperShape: opening_mm: 0 is out of range; allowed [2, 200] mm");
  }
}

}  // namespace
}  // namespace traytwin::yaml

#include "sim/cell_limits.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/errors.h"
#include "sim/perception_limits.h"

namespace traytwin::sim {
namespace {

// Whether `text` holds `part`, showing `text` when it does not.
::testing::AssertionResult Has(const std::string& text, const std::string& part) {
  if (text.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "\"" << text << "\" does not hold \"" << part << "\"";
}

// The message LoadSceneText throws for `text`, with its key.
std::string ErrorOf(const std::string& text) {
  try {
    LoadSceneText(text, "bad.yaml");
  } catch (const InputError& e) {
    return e.key() + ": " + e.message();
  }
  return "no error";
}

TEST(CellLimits, TheDefaultCellIsWithinEveryLimit) {
  const Scene s;
  const PartDims part{0.5 * s.part.diameter, s.part.length};
  EXPECT_FALSE(CheckCellLimits(s, part));
  EXPECT_FALSE(CheckPerceptionLimits(s, part));
}

TEST(CellLimits, TheSqueezeSinkFollowsForceTimeConstantAndMass) {
  const double sink = PadSink(15, 0.004, 0.0185);
  EXPECT_NEAR(PadSink(30, 0.004, 0.0185), 2 * sink, 1e-15);
  EXPECT_NEAR(PadSink(15, 0.008, 0.0185), 4 * sink, 1e-15);
  EXPECT_NEAR(PadSink(15, 0.004, 0.037), 0.5 * sink, 1e-15);
  // the default part: well under a tenth of its 5 mm radius
  EXPECT_GT(sink, 0.02e-3);
  EXPECT_LT(sink, 0.1e-3);
}

TEST(CellLimits, APartTooLightForTheSqueezeIsRefusedWithTheLightestAllowed) {
  const std::string e = ErrorOf("part: {mass_g: 0.01}\n");
  EXPECT_TRUE(Has(e, "part.mass_g: 0.01 g squeezed with 15 N makes the pads sink 125 mm"));
  EXPECT_TRUE(Has(e, "allowed >= 2.5 g"));
  // the lightest part allowed is allowed
  EXPECT_EQ(ErrorOf("part: {mass_g: 2.5}\n"), "no error");
}

TEST(CellLimits, ASqueezeTooHardForThePartNamesTheForce) {
  EXPECT_TRUE(Has(ErrorOf("gripper: {force_n: 1000}\n"),
                  "gripper.force_n: 1000 N on a 18.5 g part makes the pads sink 4.5 mm"));
  EXPECT_TRUE(Has(ErrorOf("gripper: {force_n: 1000}\n"), "allowed <= 111 N"));
}

TEST(CellLimits, ThePadsHoldWhatCoulombSaysAndAHeavierPartIsNotRefused) {
  EXPECT_NEAR(HeaviestHeldMass(15, 1.0, 6.0), 30 / 15.81, 1e-12);
  // the pads' friction is the larger of the two coefficients, as in MuJoCo
  Scene s;
  s.gripper.friction = 0.3;
  s.part.friction = 1.2;
  EXPECT_EQ(GripFriction(s), 1.2);
  // the physics lets it slip, and the pick says why
  EXPECT_EQ(ErrorOf("part: {mass_g: 10000}\n"), "no error");
  EXPECT_EQ(ErrorOf("gripper: {force_n: 0.1}\n"), "no error");
}

TEST(CellLimits, SoftContactsThatSinkThePartsAreRefused) {
  EXPECT_TRUE(
      Has(ErrorOf("physics: {contact_timeconst_ms: 20}\npart: {mass_g: 1000}\n"), "no error"));
  EXPECT_TRUE(Has(
      ErrorOf("physics: {contact_timeconst_ms: 20}\npart: {diameter_mm: 6, mass_g: 1000}\ntray: "
              "{hole_diameter_mm: 10}\n"),
      "physics.contact_timeconst_ms: 20 ms lets a part sink 0.436 mm into what it rests on"));
}

TEST(CellLimits, TrayOfMoreHolesThanThePhysicsHoldsIsRefused) {
  EXPECT_TRUE(Has(ErrorOf("tray: {rows: 17, cols: 16, pitch_mm: 13, hole_diameter_mm: 11}\n"
                          "part: {diameter_mm: 8}\ntilt: {fraction: 0}\n"),
                  "tray.rows: a 17 x 16 tray has 272 holes; at most 256"));
}

TEST(CellLimits, SettlingMustLastAtLeastOneWindow) {
  EXPECT_TRUE(
      Has(ErrorOf("physics: {settle_max_s: 0.05}\n"),
          "physics.settle_max_s: 0.05 s: settling ends before one window of settle_hold_s 0.1 s"));
  EXPECT_TRUE(
      Has(ErrorOf("physics: {settle_hold_s: 4}\n"), "physics.settle_hold_s: 4 s is longer"));
}

TEST(CellLimits, ThePadsMustReachThePartAndTheLiftMustPassTheSuccessMargin) {
  EXPECT_TRUE(Has(ErrorOf("pick: {floor_clearance_mm: 13}\n"),
                  "the parts stand 15 mm out of the tray and the pads need 3 mm of one to grip; "
                  "allowed [0, 12]"));
  EXPECT_TRUE(Has(ErrorOf("pick: {success_margin_mm: 23}\n"),
                  "its lowest point rises to 23 mm above the tray"));
  EXPECT_EQ(ErrorOf("pick: {floor_clearance_mm: 12, success_margin_mm: 22.5}\n"), "no error");
  // a part may slide at most the length the pads grip
  EXPECT_EQ(ErrorOf("pick: {max_slip_mm: 100, success_margin_mm: 20}\n"), "no error");
}

TEST(PerceptionLimits, CalibrationErrorsBeyondTheLocalisationsSearchAreRefused) {
  EXPECT_TRUE(Has(ErrorOf("calibration: {camera_position_error_mm: 6}\n"),
                  "calibration.camera_position_error_mm: 6 mm is beyond the 5 mm the tray "
                  "localisation searches"));
  EXPECT_TRUE(Has(ErrorOf("calibration: {tray_rotation_error_deg: 2}\n"),
                  "calibration.tray_rotation_error_deg: 2 deg is beyond the 1 deg"));
  // without the localisation the calibration is trusted as it is
  EXPECT_EQ(
      ErrorOf(
          "calibration: {camera_position_error_mm: 6}\nperception: {tray: {localise: false}}\n"),
      "no error");
}

TEST(PerceptionLimits, PartsTheSensorCannotTellFromTheTrayAreRefused) {
  // a 1 mm stereo baseline: 80 mm of height noise at 1 m
  EXPECT_TRUE(Has(ErrorOf("camera: {noise: {baseline_mm: 1}}\n"),
                  "camera.noise: the parts stand 15 mm out of the tray, within the"));
  EXPECT_TRUE(
      Has(ErrorOf("camera: {depth_unit_mm: 10}\n"), "camera.depth_unit_mm: the parts stand 15 mm"));
  // 16 rows of pixels: one spans 48 mm at the tray
  EXPECT_TRUE(Has(ErrorOf("camera: {height: 16}\n"), "camera: "));
  EXPECT_TRUE(Has(ErrorOf("perception: {segmentation: {min_points: 1000}}\n"),
                  "perception.segmentation.min_points: a part shows at most 100.2 depth pixels"));
}

TEST(PerceptionLimits, ASurfaceClearanceWithinTheTraysNoiseIsRefused) {
  EXPECT_TRUE(Has(ErrorOf("perception: {segmentation: {surface_clearance_mm: 1}}\n"),
                  "1 mm is below one sigma of the tray's height noise"));
  EXPECT_EQ(ErrorOf("perception: {segmentation: {surface_clearance_mm: 3}}\n"), "no error");
}

TEST(PerceptionLimits, GraspOptionsMustFitThePartAndTheGripper) {
  EXPECT_TRUE(
      Has(ErrorOf("perception: {grasp: {depth_below_top_mm: 16}}\n"),
          "puts the grasp below the tray's top: the parts stand 15 mm out of it; allowed [0, 15]"));
  EXPECT_TRUE(
      Has(ErrorOf("perception: {grasp: {depth_below_top_mm: 5, min_depth_below_top_mm: 5.5}}\n"),
          "perception.grasp.min_depth_below_top_mm: 5.5 mm is deeper than the deepest grasp tried, "
          "depth_below_top_mm 5; allowed [0, 5]"));
  EXPECT_TRUE(Has(ErrorOf("perception: {grasp: {clearance_mm: 4}}\n"),
                  "the 17 mm opening leaves 3.5 mm each side of a 10 mm part; allowed [0, 3.5]"));
}

}  // namespace
}  // namespace traytwin::sim

// Tray localisation on the committed fixture frame of the default cell whose calibration is
// off by 3 mm and 0.5 deg for the camera and the tray alike (tests/fixtures/
// miscalibrated_seed2), without the simulator: the pose is recovered to the accuracy targets
// with a stated sigma that covers the error, the result repeats, and frames without the tray
// are refused with a reason; and the options' and the clear face's checks, which need no frame.
// tray_localisation_test.cc renders the cells a fixture cannot give.

#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "common/units.h"
#include "perception/tray_localisation.h"
#include "tests/perception/fixture_frame.h"
#include "tests/perception/tray_pose_error.h"

namespace traytwin::perception {
namespace {

using test_fixture::ErrorOf;
using test_fixture::FixtureFrame;
using test_fixture::PoseError;
using test_fixture::ReadFixture;

// Both poses off by the calibration the targets name: 3 mm and 0.5 deg each.
const FixtureFrame& Miscalibrated() {
  static const FixtureFrame r = ReadFixture("miscalibrated_seed2");
  return r;
}

TEST(TrayLocalisation, OptionsAreCheckedAgainstTheSchemaRangesAndTheBandsShare) {
  EXPECT_FALSE(TrayLocalisationOptions{}.Validate());
  TrayLocalisationOptions bad;
  bad.min_plane_fraction = 1.5;
  EXPECT_EQ(bad.Validate().Message(), "min_plane_fraction: 1.5 is out of range; allowed [0, 1]");
  // the band of 3 sigma holds erf(3 / sqrt 2) = 99.73 % of the face's points, no more
  bad.min_plane_fraction = 0.998;
  EXPECT_EQ(bad.Validate().Message(),
            "min_plane_fraction: 0.998 must be below erf(inlier_sigmas / sqrt 2), the share of the "
            "top face's "
            "points its band holds under Gaussian noise, 0.9973; allowed [0, 0.9973)");
  bad.min_plane_fraction = 0.997;
  EXPECT_FALSE(bad.Validate());
  bad.iterations = 1;
  EXPECT_EQ(bad.Validate().Message(), "iterations: 1 is out of range; allowed [2, 100]");
  bad.iterations = 8;
  bad.max_rotation_error = 30 * kRadPerDeg;  // past the search's small-angle bounds
  EXPECT_EQ(bad.Validate().Message(),
            "max_rotation_error_deg: 30 is out of range; allowed [0, 28] deg");
}

// A 1 x 1 tray, the hole's circle clear of the outline's band: the face clear of both by `reach`
// is the square shrunk by twice the reach less the circle grown by it.
TEST(TrayLocalisation, TheFaceClearOfTheRimsIsTheSquareLessTheGrownCircle) {
  TrayPrior tray;
  tray.rows = tray.cols = 1;
  tray.pitch = 0.02;
  tray.hole_diameter = 0.012;
  tray.margin = 0.01;
  const double side = tray.pitch + 2 * tray.margin, r = 0.5 * tray.hole_diameter;
  const double face = side * side - M_PI * r * r;
  EXPECT_NEAR(TopFaceShareClear(tray, 0), 1.0, 1e-12);
  for (const double reach : {0.0005, 0.002, 0.005}) {
    const double clear = (side - 2 * reach) * (side - 2 * reach) - M_PI * (r + reach) * (r + reach);
    // samples a 64th of the pitch apart: each boundary, the square's and the circle's, is
    // placed to within one of them
    const double step = tray.pitch / 64;
    const double boundary = 4 * (side - 2 * reach) + 2 * M_PI * (r + reach);
    EXPECT_NEAR(TopFaceShareClear(tray, reach), clear / face, step * boundary / face) << reach;
  }
  // webs and margin narrower than twice the reach: nothing clear
  EXPECT_EQ(TopFaceShareClear(tray, 0.02), 0.0);
}

TEST(TrayLocalisation, RecoversCameraAndTrayCalibrationErrorsAtOneMetre) {
  const FixtureFrame& r = Miscalibrated();
  const PoseError given = ErrorOf(r.frame, r.truth, r.tray.X_WT);
  ASSERT_GT(given.translation, 0.005) << "the calibration errors must matter";
  const TrayLocalisation found = LocaliseTray(r.frame, r.tray, r.noise);
  ASSERT_TRUE(found.ok) << found.reason;
  const PoseError e = ErrorOf(r.frame, r.truth, found.X_WT);
  EXPECT_LE(e.translation, 0.3e-3);
  EXPECT_LE(e.angle, 0.05 * kRadPerDeg);
  // the stated sigma covers the error, and means something (a tenth of a millimetre or so)
  EXPECT_LE(e.translation, 3 * found.position_sigma);
  EXPECT_LE(e.angle, 3 * found.rotation_sigma);
  EXPECT_LE(found.position_sigma, 0.15e-3);
  EXPECT_LE(found.rotation_sigma, 0.05 * kRadPerDeg);
  // what it corrected is what the calibration had wrong, and it saw the tray
  EXPECT_NEAR(found.correction_translation.norm(),
              (r.tray.X_WT.translation() - found.X_WT.translation()).norm(), 1e-12);
  EXPECT_GT(found.correction_angle, 0.2 * kRadPerDeg);
  EXPECT_GT(found.plane_points, 10000);
  EXPECT_GT(found.rim_points, 100);
  EXPECT_GT(found.outline_points, 100);
  EXPECT_LT(found.plane_rms, 3e-3);
}

TEST(TrayLocalisation, WithoutTheOutlineTheGridIsPlacedWithinHalfAPitchOfItsCalibration) {
  // a tray.json without margin and thickness (a real cell's, written by hand): no outline to
  // tell one pitch from the next, so the calibration is trusted to half a pitch (the default
  // cell's errors move the holes about 10 mm, under the 12 mm half pitch)
  const FixtureFrame& r = Miscalibrated();
  TrayPrior bare = r.tray;
  bare.margin = bare.thickness = 0;
  const TrayLocalisation found = LocaliseTray(r.frame, bare, r.noise);
  ASSERT_TRUE(found.ok) << found.reason;
  EXPECT_EQ(found.outline_points, 0);
  const PoseError e = ErrorOf(r.frame, r.truth, found.X_WT);
  EXPECT_LE(e.translation, 0.3e-3);
  EXPECT_LE(e.angle, 0.05 * kRadPerDeg);
}

TEST(TrayLocalisation, TheSameFrameGivesTheSameResult) {
  const FixtureFrame& r = Miscalibrated();
  const TrayLocalisation a = LocaliseTray(r.frame, r.tray, r.noise);
  const TrayLocalisation b = LocaliseTray(r.frame, r.tray, r.noise);
  ASSERT_TRUE(a.ok);
  EXPECT_TRUE(a.X_WT.matrix() == b.X_WT.matrix());
  EXPECT_TRUE(a.covariance == b.covariance);
}

TEST(TrayLocalisation, RelocatedHolesLieWhereTheCameraSeesThem) {
  const FixtureFrame& r = Miscalibrated();
  const TrayLocalisation found = LocaliseTray(r.frame, r.tray, r.noise);
  ASSERT_TRUE(found.ok) << found.reason;
  const TrayPrior moved = RelocatedTray(r.tray, found);
  const Eigen::Isometry3d X_TW_true = r.truth.X_WT.inverse();
  double worst = 0;
  for (size_t i = 0; i < moved.holes.size(); ++i) {
    // the hole in the camera frame, as perception will place it, against the true one
    const Eigen::Vector3d p_C = r.frame.camera.X_WC.inverse() * moved.holes[i].p_W;
    const Eigen::Vector3d p_T_true = X_TW_true * (r.truth.X_WC * p_C);
    const TrayHole& h = moved.holes[i];
    const Eigen::Vector3d nominal((h.hole[1] - 0.5 * (moved.cols - 1)) * moved.pitch,
                                  (0.5 * (moved.rows - 1) - h.hole[0]) * moved.pitch, 0);
    worst = std::max(worst, (p_T_true - nominal).norm());
  }
  EXPECT_LE(worst, 0.3e-3);
  EXPECT_TRUE(RelocatedTray(r.tray, TrayLocalisation{}).X_WT.matrix() == r.tray.X_WT.matrix());
}

// The miscalibrated frame changed by `edit`: refused, with a reason that matches `pattern`, the
// given pose kept.
void ExpectRefusal(const std::function<void(Frame*)>& edit, const char* pattern) {
  const FixtureFrame& r = Miscalibrated();
  Frame frame = r.frame;
  edit(&frame);
  const TrayLocalisation found = LocaliseTray(frame, r.tray, r.noise);
  EXPECT_FALSE(found.ok);
  EXPECT_TRUE(found.X_WT.matrix() == r.tray.X_WT.matrix());
  EXPECT_TRUE(testing::internal::RE::PartialMatch(found.reason, testing::internal::RE(pattern)))
      << found.reason;
}

TEST(TrayLocalisation, RefusesAFrameWithoutDepth) {
  ExpectRefusal([](Frame* f) { f->depth.setTo(0); },
                "^only 0 depth points lie on a plane near the calibrated tray top \\(at least "
                "[0-9]+ needed\\)$");
}

TEST(TrayLocalisation, RefusesWhenTheCameraLooksAway) {
  ExpectRefusal(
      [](Frame* f) {
        f->camera.X_WC.rotate(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()));
      },
      "^only 0 % of the calibrated tray's top face lies in the image \\(at least 50 % "
      "needed\\)$");
}

TEST(TrayLocalisation, RefusesATrayMostlyOutOfView) {
  // the frame cut down to its left part, where a sixth of the tray shows
  ExpectRefusal(
      [](Frame* f) {
        const cv::Rect keep(0, 0, 570, f->rgb.rows);
        f->rgb = f->rgb(keep).clone();
        f->depth = f->depth(keep).clone();
        f->mask = cv::Mat();
        f->camera.intrinsics.width = keep.width;
      },
      "^only 1[0-9] % of the calibrated tray's top face lies in the image");
}

}  // namespace
}  // namespace traytwin::perception

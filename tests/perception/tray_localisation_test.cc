// Tray localisation on rendered frames of the default cell (d415 noise) whose calibration is off
// by the scene's calibration errors: the pose is recovered to the accuracy targets with a stated
// sigma that covers the error, the outline fixes offsets beyond half a pitch, the result repeats,
// and frames without the tray are refused with a reason.

#include "perception/tray_localisation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>

#include "common/units.h"
#include "sim/capture.h"
#include "sim/cell.h"
#include "sim/depth_sensor.h"
#include "tests/sim/test_gl.h"
#include "tests/sim/test_scenes.h"

namespace traytwin::perception {
namespace {

// A settled, rendered cell and the depth noise perception assumes for its camera.
struct Rendered {
  sim::Scene scene;
  DepthNoise noise;
  sim::Capture cap;
};

Rendered Render(const std::function<void(sim::Scene*)>& edit) {
  sim::test_gl::Shared();
  Rendered r;
  r.scene = sim::LoadScene(sim::test_scenes::SceneFile("default.yaml"));
  edit(&r.scene);
  sim::Cell cell(r.scene);
  const sim::SettleReport settle = cell.Settle();
  sim::Renderer renderer(cell.model());
  r.cap = sim::CaptureFrame(cell, renderer, &settle);
  r.noise = sim::PerceivedDepthNoise(r.scene.camera);
  return r;
}

// Both poses off by the calibration the targets name: 3 mm and 0.5 deg each.
const Rendered& Miscalibrated() {
  static const Rendered r = Render([](sim::Scene* s) {
    s->seed = 2;
    s->calibration.camera_position_error = s->calibration.tray_position_error = 0.003;
    s->calibration.camera_rotation_error = s->calibration.tray_rotation_error = 0.5 * kRadPerDeg;
  });
  return r;
}

// The tray relative to the camera, as found (or as given) against the truth: the error of the
// tray frame's origin and the angle between the two.
struct PoseError {
  double translation = 0, angle = 0;
};

PoseError ErrorOf(const Rendered& r, const Eigen::Isometry3d& X_WT) {
  const Eigen::Isometry3d X_CT = r.cap.frame.camera.X_WC.inverse() * X_WT;
  const Eigen::Isometry3d X_CT_true = r.cap.truth.X_WC.inverse() * r.cap.truth.X_WT;
  const Eigen::Isometry3d E = X_CT_true.inverse() * X_CT;
  return {E.translation().norm(), Eigen::AngleAxisd(E.linear()).angle()};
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
  const Rendered& r = Miscalibrated();
  const PoseError given = ErrorOf(r, r.cap.tray.X_WT);
  ASSERT_GT(given.translation, 0.005) << "the calibration errors must matter";
  const TrayLocalisation found = LocaliseTray(r.cap.frame, r.cap.tray, r.noise);
  ASSERT_TRUE(found.ok) << found.reason;
  const PoseError e = ErrorOf(r, found.X_WT);
  EXPECT_LE(e.translation, 0.3e-3);
  EXPECT_LE(e.angle, 0.05 * kRadPerDeg);
  // the stated sigma covers the error, and means something (a tenth of a millimetre or so)
  EXPECT_LE(e.translation, 3 * found.position_sigma);
  EXPECT_LE(e.angle, 3 * found.rotation_sigma);
  EXPECT_LE(found.position_sigma, 0.15e-3);
  EXPECT_LE(found.rotation_sigma, 0.05 * kRadPerDeg);
  // what it corrected is what the calibration had wrong, and it saw the tray
  EXPECT_NEAR(found.correction_translation.norm(),
              (r.cap.tray.X_WT.translation() - found.X_WT.translation()).norm(), 1e-12);
  EXPECT_GT(found.correction_angle, 0.2 * kRadPerDeg);
  EXPECT_GT(found.plane_points, 10000);
  EXPECT_GT(found.rim_points, 100);
  EXPECT_GT(found.outline_points, 100);
  EXPECT_LT(found.plane_rms, 3e-3);
}

TEST(TrayLocalisation, OutlineFixesAnOffsetBeyondHalfAPitch) {
  // the camera turned 1 deg (the most the defaults allow): every hole 15-20 mm off, more than
  // half the 24 mm pitch, so the hole grid alone would be placed one hole off
  const Rendered r = Render([](sim::Scene* s) {
    s->seed = 3;
    s->calibration.camera_rotation_error = 1.0 * kRadPerDeg;
  });
  const Eigen::Isometry3d X_CT_given = r.cap.frame.camera.X_WC.inverse() * r.cap.tray.X_WT;
  const Eigen::Isometry3d X_CT_true = r.cap.truth.X_WC.inverse() * r.cap.truth.X_WT;
  const Eigen::Vector3d off_T = X_CT_true.inverse() * X_CT_given.translation();
  ASSERT_GT(off_T.head<2>().norm(), 0.5 * r.scene.tray.pitch);
  const TrayLocalisation found = LocaliseTray(r.cap.frame, r.cap.tray, r.noise);
  ASSERT_TRUE(found.ok) << found.reason;
  const PoseError e = ErrorOf(r, found.X_WT);
  EXPECT_LE(e.translation, 0.3e-3);
  EXPECT_LE(e.angle, 0.05 * kRadPerDeg);
}

// Stereo depth 1.6 m away: the 9 px matching window draws each 6 px part into the tray around
// it, so that what stands in the holes reads near the face's height, and on these trays the
// holes' pattern alone put the grid half a pitch off (the outline then could not tell which
// multiple of the pitch it lay at). The parts standing above the face count as what the holes
// hold, and the outline chooses between the phase and the one half a pitch over.
TEST(TrayLocalisation, StereoDepthAtOnePointSixMetresStillPlacesTheGrid) {
  for (int seed : {2107036044, 576955452}) {
    const Rendered r = Render([&](sim::Scene* s) {
      s->seed = seed;
      s->camera.distance = 1.6;
      s->camera.depth_model = sim::DepthModel::kStereo;
    });
    const TrayLocalisation found = LocaliseTray(r.cap.frame, r.cap.tray, r.noise);
    ASSERT_TRUE(found.ok) << "seed " << seed << ": " << found.reason;
    const PoseError e = ErrorOf(r, found.X_WT);
    std::printf("seed %d: %.2f mm, %.3f deg\n", seed, e.translation * 1e3, e.angle / kRadPerDeg);
    // every hole, the farthest from the centre turned by the angle, placed within the play a
    // part has in its hole (2 mm each side)
    const double corner = std::sqrt(2.0) * 0.5 * (r.scene.tray.cols - 1) * r.scene.tray.pitch;
    const double play = 0.5 * (r.scene.tray.hole_diameter - r.scene.part.diameter);
    EXPECT_LE(e.translation + e.angle * corner, play) << "seed " << seed;
  }
}

TEST(TrayLocalisation, WithoutTheOutlineTheGridIsPlacedWithinHalfAPitchOfItsCalibration) {
  // a tray.json without margin and thickness (a real cell's, written by hand): no outline to
  // tell one pitch from the next, so the calibration is trusted to half a pitch (the default
  // cell's errors move the holes about 10 mm, under the 12 mm half pitch)
  const Rendered& r = Miscalibrated();
  TrayPrior bare = r.cap.tray;
  bare.margin = bare.thickness = 0;
  const TrayLocalisation found = LocaliseTray(r.cap.frame, bare, r.noise);
  ASSERT_TRUE(found.ok) << found.reason;
  EXPECT_EQ(found.outline_points, 0);
  const PoseError e = ErrorOf(r, found.X_WT);
  EXPECT_LE(e.translation, 0.3e-3);
  EXPECT_LE(e.angle, 0.05 * kRadPerDeg);
}

// A calibration trusted exactly (no position or rotation searched) still finds the tray: the
// search covers at least what the sensor's noise leaves unknown.
TEST(TrayLocalisation, ACalibrationTrustedExactlyIsNotSearchedAndStillFound) {
  const Rendered r = Render([](sim::Scene* s) {
    s->seed = 4;
    s->calibration.camera_position_error = s->calibration.tray_position_error = 0;
    s->calibration.camera_rotation_error = s->calibration.tray_rotation_error = 0;
  });
  TrayLocalisationOptions trusted;
  trusted.max_position_error = trusted.max_rotation_error = 0;
  const TrayLocalisation found = LocaliseTray(r.cap.frame, r.cap.tray, r.noise, trusted);
  ASSERT_TRUE(found.ok) << found.reason;
  const PoseError e = ErrorOf(r, found.X_WT);
  EXPECT_LE(e.translation, 0.3e-3);
  EXPECT_LE(e.angle, 0.05 * kRadPerDeg);
}

TEST(TrayLocalisation, TheSameFrameGivesTheSameResult) {
  const Rendered& r = Miscalibrated();
  const TrayLocalisation a = LocaliseTray(r.cap.frame, r.cap.tray, r.noise);
  const TrayLocalisation b = LocaliseTray(r.cap.frame, r.cap.tray, r.noise);
  ASSERT_TRUE(a.ok);
  EXPECT_TRUE(a.X_WT.matrix() == b.X_WT.matrix());
  EXPECT_TRUE(a.covariance == b.covariance);
}

TEST(TrayLocalisation, RelocatedHolesLieWhereTheCameraSeesThem) {
  const Rendered& r = Miscalibrated();
  const TrayLocalisation found = LocaliseTray(r.cap.frame, r.cap.tray, r.noise);
  ASSERT_TRUE(found.ok) << found.reason;
  const TrayPrior moved = RelocatedTray(r.cap.tray, found);
  const Eigen::Isometry3d X_TW_true = r.cap.truth.X_WT.inverse();
  double worst = 0;
  for (size_t i = 0; i < moved.holes.size(); ++i) {
    // the hole in the camera frame, as perception will place it, against the true one
    const Eigen::Vector3d p_C = r.cap.frame.camera.X_WC.inverse() * moved.holes[i].p_W;
    const Eigen::Vector3d p_T_true = X_TW_true * (r.cap.truth.X_WC * p_C);
    const TrayHole& h = moved.holes[i];
    const Eigen::Vector3d nominal((h.hole[1] - 0.5 * (moved.cols - 1)) * moved.pitch,
                                  (0.5 * (moved.rows - 1) - h.hole[0]) * moved.pitch, 0);
    worst = std::max(worst, (p_T_true - nominal).norm());
  }
  EXPECT_LE(worst, 0.3e-3);
  EXPECT_TRUE(RelocatedTray(r.cap.tray, TrayLocalisation{}).X_WT.matrix() ==
              r.cap.tray.X_WT.matrix());
}

// The miscalibrated frame changed by `edit`: refused, with a reason that matches `pattern`, the
// given pose kept.
void ExpectRefusal(const std::function<void(Frame*)>& edit, const char* pattern) {
  const Rendered& r = Miscalibrated();
  Frame frame = r.cap.frame;
  edit(&frame);
  const TrayLocalisation found = LocaliseTray(frame, r.cap.tray, r.noise);
  EXPECT_FALSE(found.ok);
  EXPECT_TRUE(found.X_WT.matrix() == r.cap.tray.X_WT.matrix());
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

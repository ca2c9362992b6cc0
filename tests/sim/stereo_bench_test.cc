// The stereo depth model through its renders, on the depth bench and in a cell: Intel's RMS
// error on a plane, the projector's shadow, and the same depth for a seed on any thread count.

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "common/units.h"
#include "sim/capture.h"
#include "sim/cell.h"
#include "sim/mjcf_builder.h"
#include "sim/mujoco_runtime.h"
#include "sim/renderer.h"
#include "sim/scene.h"
#include "sim/sensor_bench.h"
#include "tests/sim/test_gl.h"
#include "tests/sim/test_scenes.h"

namespace traytwin::sim {
namespace {

CameraConfig Stereo() {
  CameraConfig camera;
  camera.depth_model = DepthModel::kStereo;
  return camera;
}

double Fx(const CameraConfig& camera) { return 0.5 * camera.height / std::tan(0.5 * camera.fovy); }

// Intel's D400 tuning guide: RMS = z^2 subpixel / (fx baseline), subpixel 0.08 px typical
double IntelRms(double z, const CameraConfig& camera) {
  return z * z * 0.08 / (Fx(camera) * camera.stereo.baseline);
}

TEST(StereoBench, APlaneAtOneMetreHasTheRmsErrorOfIntelsFormula) {
  test_gl::Shared();
  const CameraConfig camera = Stereo();
  // square to the camera (one subpixel phase) and turned 10 deg (all phases); the issue's
  // bound, 25 %
  for (double yaw : {0.0, 10 * kPi / 180}) {
    BenchTarget wall;
    wall.distance = 1.0;
    wall.board_yaw = yaw;
    const PlaneFigures p =
        MeasurePlane(RenderBench(camera, wall, 1), camera.depth_unit, Fx(camera));
    SCOPED_TRACE("yaw " + std::to_string(yaw));
    EXPECT_NEAR(p.rms, IntelRms(1.0, camera), 0.25 * IntelRms(1.0, camera));
    EXPECT_GT(p.fill_rate, 0.9);
    EXPECT_LT(std::fabs(p.bias), 3 * IntelRms(1.0, camera));
  }
}

TEST(StereoBench, APartInTheProjectorsShadowGetsNoDepth) {
  test_gl::Shared();
  const CameraConfig camera = Stereo();
  BenchTarget target;
  target.distance = 1.0;
  target.parts = {Eigen::Vector2d::Zero()};
  // of the board's colour: a dark part's outline against the board, lit by ambient IR alone,
  // is texture of its own and is matched (as a real matcher would)
  target.part_color = target.board_color;
  // a bar halfway to the board on the projector's line to the part, clear of both imagers'
  // and the colour camera's lines to it (they pass 7.5 mm and more from its centre, the bar
  // is 8 mm wide)
  const double top = target.distance - target.part_height;
  const double projector_x = camera.stereo.projector_offset - camera.stereo.color_offset;
  target.bar_distance = 0.5;
  const double along = (top - target.bar_distance) / top;
  target.bar_x = along * projector_x;
  auto PartFill = [&](const BenchTarget& t) {
    const BenchFrame f = RenderBench(camera, t, 3);

    // the part's pixels two in from its outline: what the matching window sees there is the part
    cv::Mat inner;
    cv::erode(f.parts == 1, inner, cv::Mat(), cv::Point(-1, -1), 2);
    const int n = cv::countNonZero(inner);
    EXPECT_GE(n, 10);  // a 9.4 px part, 5 px across once eroded
    return double(cv::countNonZero(inner & (f.depth > 0))) / n;
  };
  EXPECT_LT(PartFill(target), 0.02);
  BenchTarget lit = target;
  lit.bar_x.reset();
  EXPECT_GT(PartFill(lit), 0.9);
}

// The head's geometry: the left imager's exact disparities, moved into the colour camera's
// image, give the colour camera's own depth (to the depth unit, off the parts' outlines, where
// each camera sees past a part what the other does not).
TEST(StereoBench, ExactDisparitiesGiveTheColourCamerasDepth) {
  test_gl::Shared();
  const CameraConfig camera = Stereo();
  BenchTarget target;
  target.distance = 0.7;
  target.parts = PartGrid(3, 3, 0.03);
  const ModelPtr model = LoadModelFromXml(BenchMjcf(camera, target));
  const DataPtr data = MakeData(model.get());
  mj_forward(model.get(), data.get());
  Renderer renderer(model.get());
  const std::vector<uint16_t> none(model->ngeom, 0);
  cv::Mat left, colour, ids;
  renderer.RenderDepthAndInstances(
      data.get(), RequireId(model.get(), mjOBJ_CAMERA, mjcf_names::kIrLeft), none, &left, &ids);
  renderer.RenderDepthAndInstances(
      data.get(), RequireId(model.get(), mjOBJ_CAMERA, mjcf_names::kCamera), none, &colour, &ids);
  const double fb = Fx(camera) * camera.stereo.baseline;
  cv::Mat disparity(left.size(), CV_32FC1, cv::Scalar(0));
  for (int r = 0; r < left.rows; ++r) {
    for (int c = 0; c < left.cols; ++c) {
      if (left.at<float>(r, c) > 0)
        disparity.at<float>(r, c) = static_cast<float>(fb / left.at<float>(r, c));
    }
  }
  const cv::Mat moved =
      DisparityToColourDepth(disparity, Fx(camera), camera.stereo, camera.depth_unit);
  // off the outlines: where the colour camera's depth is flat over 5 x 5
  cv::Mat lo, hi;
  cv::erode(colour, lo, cv::Mat::ones(5, 5, CV_8U));
  cv::dilate(colour, hi, cv::Mat::ones(5, 5, CV_8U));
  long n = 0, off = 0;
  for (int r = 0; r < colour.rows; ++r) {
    // the colour camera sees d * 15 / 55 (20 px here) right of what the left imager does
    for (int c = 40; c < colour.cols - 40; ++c) {
      if (hi.at<float>(r, c) - lo.at<float>(r, c) > 1e-3f) continue;
      ++n;
      const double z = moved.at<uint16_t>(r, c) * camera.depth_unit;
      off += !(std::fabs(z - colour.at<float>(r, c)) <= camera.depth_unit);
    }
  }
  ASSERT_GT(n, 100000);
  EXPECT_LT(double(off) / n, 1e-3);
}

TEST(StereoBench, TheSameSeedGivesTheSameDepthWhateverTheThreadCount) {
  test_gl::Shared();
  const CameraConfig camera = Stereo();
  BenchTarget target;
  target.distance = 0.8;
  target.parts = PartGrid(2, 3, 0.024);
  // the machine's threads first: once limited to one, TBB keeps the limit
  const int threads = cv::getNumThreads();
  const cv::Mat many = RenderBench(camera, target, 5).depth;
  cv::setNumThreads(1);
  const cv::Mat one = RenderBench(camera, target, 5).depth;
  cv::setNumThreads(threads);
  EXPECT_EQ(cv::norm(many, one, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(RenderBench(camera, target, 6).depth, one, cv::NORM_L1), 0.0);
}

TEST(StereoCell, ACellFrameGetsStereoDepthOnTheTrayAndItsParts) {
  test_gl::Shared();
  Scene scene = LoadScene(test_scenes::SceneFile("default.yaml"));
  scene.camera.depth_model = DepthModel::kStereo;
  Cell cell(scene);
  cell.Settle();
  Renderer renderer(cell.model());
  const Capture cap = CaptureFrame(cell, renderer);
  ASSERT_EQ(cap.frame.depth.type(), CV_16UC1);
  const cv::Mat on_parts = cap.frame.mask > 0;
  const double part_fill =
      double(cv::countNonZero(on_parts & (cap.frame.depth > 0))) / cv::countNonZero(on_parts);
  EXPECT_GT(part_fill, 0.8);
  EXPECT_EQ(cap.stereo.left_ir.size(), cap.frame.depth.size());
  EXPECT_GT(cap.stereo.num_disparities, 0);
}

// scenes/fitted_d415.yaml holds the d415 parameters scripts/fit_depth_model.py fitted to the
// stereo model (the default cell's part, tray colour and camera). Over the fit's seeds (1-3), at
// the three distances: plane RMS, the fill rates on a wall, on parts and on the board
// around them and the edge fattening each within the 20 %, and the noise shared by
// samples 4 px apart within 0.05 of the stereo model's. The stereo model's fattening grows from
// 0.5 px at 1 m to 0.9 px at 1.5 m, where the part is narrower than the window: the d415 model's
// width widens the edges its window resolves (near), its window's blend the others (far). One
// seed's figures scatter about the mean (seed 1's fattening at 1 m lies 21 % off), so the
// test takes the fit's mean.
TEST(FittedD415, ItsStatisticsMatchTheStereoModelsAtThreeDistances) {
  test_gl::Shared();
  const CameraConfig stereo = Stereo();
  CameraConfig d415 = stereo;
  d415.depth_model = DepthModel::kD415;
  d415.noise = LoadScene(test_scenes::SceneFile("fitted_d415.yaml")).camera.noise;
  const double fx = Fx(stereo);
  const std::vector<uint64_t> seeds = {1, 2, 3};
  for (double z : {0.6, 1.0, 1.5}) {
    SCOPED_TRACE("at " + std::to_string(z) + " m");
    BenchTarget wall;
    wall.distance = z;
    wall.board_yaw = 10 * kPi / 180;
    BenchTarget parts;
    parts.distance = z;
    parts.parts = PartGrid(5, 7, 0.024);
    // per model: plane RMS, wall fill, part fill, board fill, correlation at 4 px, fattening
    std::array<std::array<double, 6>, 2> mean{};
    for (uint64_t seed : seeds) {
      for (int m = 0; m < 2; ++m) {
        const CameraConfig& camera = m == 0 ? stereo : d415;
        const PlaneFigures p = MeasurePlane(RenderBench(camera, wall, seed), camera.depth_unit, fx);
        const PartFigures f =
            MeasureParts(RenderBench(camera, parts, seed), parts, camera.depth_unit, fx);
        const double figures[6] = {p.rms,
                                   p.fill_rate,
                                   f.part_fill_rate,
                                   f.board_fill_rate,
                                   p.correlation[2],
                                   f.edge_fattening_px};
        for (int k = 0; k < 6; ++k) mean[m][k] += figures[k] / seeds.size();
      }
    }
    const char* names[6] = {"plane RMS",  "wall fill",        "part fill",
                            "board fill", "correlation 4 px", "fattening"};
    for (int k = 0; k < 6; ++k) {
      const double tolerance = k == 4 ? 0.05 : 0.2 * mean[0][k];
      EXPECT_NEAR(mean[1][k], mean[0][k], tolerance) << names[k];
    }
  }
}

}  // namespace
}  // namespace traytwin::sim

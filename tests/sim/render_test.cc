// Rendering tests. ctest runs this program twice, with TRAYTWIN_GL=egl and =osmesa, so every
// property below is checked on both backends.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <set>

#include "perception/camera.h"
#include "perception/depth_to_cloud.h"
#include "sim/capture.h"
#include "sim/cell.h"
#include "sim/depth_sensor.h"
#include "sim/gl_context.h"
#include "sim/mujoco_runtime.h"
#include "sim/renderer.h"
#include "sim/tray_mesh.h"
#include "tests/sim/test_scenes.h"

namespace traytwin::sim {
namespace {

// One context for the whole test program (a process keeps one backend).
GlContext& Gl() {
  static std::unique_ptr<GlContext> gl = GlContext::Create();
  return *gl;
}

TEST(Render, UsesTheBackendAskedFor) {
  const char* env = std::getenv("TRAYTWIN_GL");
  ASSERT_NE(env, nullptr) << "ctest sets TRAYTWIN_GL";
  EXPECT_STREQ(GlBackendName(Gl().backend()), env);
  EXPECT_FALSE(Gl().Renderer().empty());
}

TEST(Render, DepthOfAPlaneAtAKnownDistanceIsMetric) {
  Gl();
  const ModelPtr m = LoadModelFromXml(R"(
    <mujoco>
      <statistic extent="1"/>
      <visual><global offwidth="320" offheight="240"/><map znear="0.1" zfar="3"/>
        <quality offsamples="0"/></visual>
      <worldbody>
        <camera name="c" pos="0 0 0" xyaxes="1 0 0 0 1 0" fovy="60"/>
        <geom type="box" size="3 3 0.01" pos="0 0 -0.81"/>
        <geom type="box" size="0.03 0.03 0.01" pos="0.2 0.1 -0.51"/>
      </worldbody>
    </mujoco>)");
  DataPtr d = MakeData(m.get());
  mj_forward(m.get(), d.get());
  Renderer renderer(m.get());
  cv::Mat depth, instances;
  renderer.RenderDepthAndInstances(d.get(), 0, std::vector<uint16_t>(m->ngeom, 0), &depth,
                                   &instances);
  const perception::CameraIntrinsics k = perception::IntrinsicsFromFovy(320, 240, 60 * M_PI / 180);
  // the small block, 0.5 m away, seen where the intrinsics put its centre (image y is down)
  const Eigen::Vector2d px = k.Project(Eigen::Vector3d(0.2, -0.1, 0.5));
  EXPECT_NEAR(depth.at<float>(std::lround(px.y()), std::lround(px.x())), 0.5, 0.5e-3);
  // every other pixel sees the plane 0.8 m away
  int plane = 0;
  for (int v = 0; v < depth.rows; ++v) {
    for (int u = 0; u < depth.cols; ++u) {
      const float z = depth.at<float>(v, u);
      if (z < 0.53) continue;  // the block: its front face and sides
      ASSERT_NEAR(z, 0.8, 0.5e-3) << "pixel " << u << ", " << v;
      ++plane;
    }
  }
  EXPECT_GT(plane, 70000);
}

TEST(Render, D415NoiseOnARenderedPlaneAtOneMetreMatchesTheStereoFormula) {
  Gl();
  const ModelPtr m = LoadModelFromXml(R"(
    <mujoco>
      <statistic extent="1"/>
      <visual><global offwidth="640" offheight="480"/><map znear="0.3" zfar="2"/>
        <quality offsamples="0"/><headlight ambient="0.6 0.6 0.6" diffuse="0.4 0.4 0.4"/></visual>
      <worldbody>
        <camera name="c" pos="0 0 0" xyaxes="1 0 0 0 1 0" fovy="42"/>
        <geom type="box" size="3 3 0.01" pos="0 0 -1.01" rgba="0.8 0.8 0.8 1"/>
      </worldbody>
    </mujoco>)");
  DataPtr d = MakeData(m.get());
  mj_forward(m.get(), d.get());
  Renderer renderer(m.get());
  const cv::Mat rgb = renderer.RenderRgb(d.get(), 0);
  cv::Mat depth, instances;
  renderer.RenderDepthAndInstances(d.get(), 0, std::vector<uint16_t>(m->ngeom, 0), &depth,
                                   &instances);
  CameraConfig cam;  // d415 defaults
  const double fx = perception::IntrinsicsFromFovy(640, 480, 42 * M_PI / 180).fx;
  const cv::Mat raw = SimulateDepth(depth, rgb, cam, fx, 1);
  double sum = 0, sum2 = 0;
  int n = 0;
  for (int v = 140; v < 340; ++v) {
    for (int u = 220; u < 420; ++u) {
      const double z = raw.at<uint16_t>(v, u) * cam.depth_unit;
      ASSERT_GT(z, 0) << "a bright flat patch loses no depth";
      sum += z;
      sum2 += z * z;
      ++n;
    }
  }
  const double mean = sum / n, stddev = std::sqrt(sum2 / n - mean * mean);
  const double expected = StereoDepthSigma(1.0, fx, cam.noise);
  EXPECT_NEAR(mean, 1.0, 0.2e-3);
  EXPECT_NEAR(stddev, expected, 0.2 * expected);
}

// The default tray with ideal depth, settled and captured once per test.
class CapturedTray : public ::testing::Test {
 protected:
  void SetUp() override {
    Scene scene = LoadScene(test_scenes::SceneFile("default.yaml"));
    scene.camera.depth_model = DepthModel::kIdeal;
    Gl();
    cell_ = std::make_unique<Cell>(scene);
    settle_ = cell_->Settle();
    renderer_ = std::make_unique<Renderer>(cell_->model());
    cap_ = CaptureFrame(*cell_, *renderer_, &settle_);
    EXPECT_TRUE(TakeMujocoWarnings().empty());
  }
  std::unique_ptr<Cell> cell_;
  SettleReport settle_;
  std::unique_ptr<Renderer> renderer_;
  Capture cap_;
};

// Distance from a point in the part frame to the surface of a capped cylinder.
double CylinderSurfaceDistance(const Eigen::Vector3d& p, double r, double half) {
  const double rho = std::hypot(p.x(), p.y()), z = std::fabs(p.z());
  if (rho <= r && z <= half) return std::min(r - rho, half - z);
  return std::hypot(std::max(rho - r, 0.0), std::max(z - half, 0.0));
}

TEST_F(CapturedTray, MaskHoldsEveryPartOnce) {
  std::set<int> ids;
  for (int v = 0; v < cap_.frame.mask.rows; ++v) {
    for (int u = 0; u < cap_.frame.mask.cols; ++u) ids.insert(cap_.frame.mask.at<uint16_t>(v, u));
  }
  EXPECT_EQ(ids.size(), 65u);  // 0 and 1..64
  EXPECT_EQ(*ids.rbegin(), 64);
}

TEST_F(CapturedTray, EachPartsTopProjectsIntoItsOwnMask) {
  const perception::CameraInfo& cam = cap_.frame.camera;
  for (const perception::PartTruth& t : cap_.truth.parts) {
    const Eigen::Vector2d px = cam.intrinsics.Project(cam.X_WC.inverse() * t.top_W);
    const int u = std::lround(px.x()), v = std::lround(px.y());
    EXPECT_EQ(cap_.frame.mask.at<uint16_t>(v, u), t.mask_id)
        << "part at [" << t.hole[0] << ", " << t.hole[1] << "]";
    EXPECT_GE(u, t.bbox[0]);
    EXPECT_LE(u, t.bbox[2]);
    EXPECT_GE(v, t.bbox[1]);
    EXPECT_LE(v, t.bbox[3]);
    EXPECT_GT(t.visible_fraction, 0.5);
    EXPECT_LE(t.visible_fraction, 1.0);
  }
}

TEST_F(CapturedTray, MaskPixelsBackProjectOntoTheirPartsSurface) {
  const Layout& layout = cell_->layout();
  for (const perception::PartTruth& t : cap_.truth.parts) {
    const auto points = perception::BackProject(cap_.frame, {}, cap_.frame.mask, t.mask_id);
    ASSERT_GT(points.size(), 30u);
    const Eigen::Isometry3d X_PW = t.X_WP.inverse();
    double worst = 0;
    for (const auto& p : points) {
      worst = std::max(
          worst, CylinderSurfaceDistance(X_PW * p, layout.part.radius, 0.5 * layout.part.length));
    }
    EXPECT_LT(worst, 1e-3) << "part at [" << t.hole[0] << ", " << t.hole[1] << "]";
  }
}

TEST_F(CapturedTray, TraySurfaceIsWhereTheModelPutsIt) {
  const Layout& layout = cell_->layout();
  const Eigen::Vector2d half = TrayHalfExtents(cell_->scene().tray);
  const Eigen::Isometry3d X_TW = layout.X_WT.inverse();
  int count = 0;
  double worst = 0;
  for (const Eigen::Vector3d& p_W : perception::BackProject(cap_.frame, {}, cap_.frame.mask, 0)) {
    const Eigen::Vector3d p = X_TW * p_W;
    if (std::fabs(p.x()) > half.x() - 1e-3 || std::fabs(p.y()) > half.y() - 1e-3 || p.z() < -5e-3)
      continue;
    bool near_hole = false;
    for (const HolePlacement& h : layout.holes) {
      const Eigen::Vector3d c = X_TW * h.X_WH.translation();
      near_hole = near_hole || std::hypot(p.x() - c.x(), p.y() - c.y()) < layout.hole.radius + 1e-3;
    }
    if (near_hole) continue;
    worst = std::max(worst, std::fabs(p.z()));
    ++count;
  }
  EXPECT_GT(count, 10000);
  EXPECT_LT(worst, 0.5e-3);
}

TEST_F(CapturedTray, RenderingTwiceGivesTheSameImages) {
  const Capture again = CaptureFrame(*cell_, *renderer_, &settle_);
  EXPECT_EQ(cv::norm(again.frame.rgb, cap_.frame.rgb, cv::NORM_INF), 0);
  EXPECT_EQ(cv::norm(again.frame.depth, cap_.frame.depth, cv::NORM_INF), 0);
  EXPECT_EQ(cv::norm(again.frame.mask, cap_.frame.mask, cv::NORM_INF), 0);
}

TEST_F(CapturedTray, DarkPartsAreDarkerThanTheTray) {
  cv::Scalar part_mean = cv::mean(cap_.frame.rgb, cap_.frame.mask > 0);
  EXPECT_LT(part_mean[0], 60);  // low albedo: the parts stay dark even lit
  const perception::PartTruth& t = cap_.truth.parts[0];
  const cv::Rect around(t.bbox[0] - 4, t.bbox[1] - 4, t.bbox[2] - t.bbox[0] + 9,
                        t.bbox[3] - t.bbox[1] + 9);
  cv::Mat tray_px = cap_.frame.mask(around) == 0;
  EXPECT_GT(cv::mean(cap_.frame.rgb(around), tray_px)[0], part_mean[0] + 40);
}

}  // namespace
}  // namespace traytwin::sim

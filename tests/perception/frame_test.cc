#include "perception/frame.h"

#include <filesystem>
#include <fstream>
#include <regex>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "common/errors.h"
#include "perception/depth_to_cloud.h"
#include "perception/ground_truth.h"
#include "perception/tray_prior.h"

namespace traytwin::perception {
namespace {

namespace fs = std::filesystem;

Frame SmallFrame() {
  Frame f;
  f.camera.intrinsics = IntrinsicsFromFovy(64, 48, 0.7);
  f.camera.depth_scale = 1e-4;
  f.camera.X_WC.translation() = Eigen::Vector3d(0.1, 0.2, 1.0);
  f.camera.X_WC.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  f.rgb = cv::Mat(48, 64, CV_8UC3, cv::Scalar(10, 20, 30));
  f.rgb.at<cv::Vec3b>(5, 7) = cv::Vec3b(255, 0, 0);  // red in RGB order
  f.depth = cv::Mat(48, 64, CV_16UC1, cv::Scalar(10000));
  f.depth.at<uint16_t>(3, 3) = 0;
  f.mask = cv::Mat(48, 64, CV_16UC1, cv::Scalar(0));
  f.mask(cv::Rect(10, 10, 5, 5)).setTo(7);
  return f;
}

std::string TempDir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("traytwin_frame_test_" + name);
  fs::remove_all(p);
  return p.string();
}

TEST(Frame, WriteThenReadGivesTheSameFrame) {
  const Frame a = SmallFrame();
  const std::string dir = TempDir("roundtrip");
  WriteFrame(dir, a);
  const Frame b = ReadFrame(dir);
  EXPECT_EQ(cv::norm(a.rgb, b.rgb, cv::NORM_INF), 0);
  EXPECT_EQ(b.rgb.at<cv::Vec3b>(5, 7), cv::Vec3b(255, 0, 0));
  EXPECT_EQ(cv::norm(a.depth, b.depth, cv::NORM_INF), 0);
  EXPECT_EQ(cv::norm(a.mask, b.mask, cv::NORM_INF), 0);
  EXPECT_DOUBLE_EQ(b.camera.intrinsics.fx, a.camera.intrinsics.fx);
  EXPECT_DOUBLE_EQ(b.camera.depth_scale, 1e-4);
  EXPECT_LT((b.camera.X_WC.matrix() - a.camera.X_WC.matrix()).norm(), 1e-15);
  // the RGB file is a normal colour PNG for other tools: red stays red
  const cv::Mat bgr = cv::imread(dir + "/rgb.png");
  EXPECT_EQ(bgr.at<cv::Vec3b>(5, 7), cv::Vec3b(0, 0, 255));
}

TEST(Frame, DepthAtGivesMetresOrNaN) {
  const Frame f = SmallFrame();
  EXPECT_DOUBLE_EQ(f.DepthAt(0, 0), 1.0);
  EXPECT_TRUE(std::isnan(f.DepthAt(3, 3)));
  EXPECT_TRUE(std::isnan(f.DepthAt(-1, 0)));
}

TEST(Frame, BackProjectSkipsMissingDepthAndHonoursTheMask) {
  const Frame f = SmallFrame();
  const auto all = BackProject(f);
  EXPECT_EQ(all.size(), 64u * 48 - 1);
  for (const auto& p : all) ASSERT_TRUE(p.allFinite());
  const auto part = BackProject(f, {}, f.mask, 7);
  EXPECT_EQ(part.size(), 25u);
  // the camera looks straight down from z = 1 m onto z = 0
  for (const auto& p : part) EXPECT_NEAR(p.z(), 0.0, 1e-9);
}

TEST(Frame, MissingOrMismatchedFilesAreNamed) {
  const std::string dir = TempDir("bad");
  WriteFrame(dir, SmallFrame());
  fs::remove(dir + "/depth.png");
  try {
    ReadFrame(dir);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_TRUE(std::regex_search(e.what(), std::regex(R"(depth\.png: missing)"))) << e.what();
  }
  cv::imwrite(dir + "/depth.png", cv::Mat(10, 10, CV_16UC1, cv::Scalar(1)));
  try {
    ReadFrame(dir);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_TRUE(std::regex_search(e.what(), std::regex(R"(depth\.png: is 10x10 but camera\.json says 64x48)"))) << e.what();
  }
  cv::imwrite(dir + "/depth.png", cv::Mat(48, 64, CV_8UC1, cv::Scalar(1)));
  EXPECT_THROW(ReadFrame(dir), InputError);
  std::ofstream(dir + "/camera.json") << "{\"width\": 64}";
  try {
    ReadFrame(dir);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_TRUE(std::regex_search(e.what(), std::regex(R"(camera\.json: height: missing)"))) << e.what();
  }
}

TEST(Frame, TrayPriorAndGroundTruthRoundTrip) {
  const std::string dir = TempDir("json");
  fs::create_directories(dir);
  TrayPrior t;
  t.rows = 1;
  t.cols = 2;
  t.pitch = 0.024;
  t.hole_diameter = 0.014;
  t.hole_depth = 0.015;
  t.holes = {{{0, 0}, {-0.012, 0, 0}}, {{0, 1}, {0.012, 0, 0}}};
  WriteTrayPrior(dir + "/tray.json", t);
  const TrayPrior t2 = ReadTrayPrior(dir + "/tray.json");
  ASSERT_EQ(t2.holes.size(), 2u);
  EXPECT_EQ(t2.holes[1].hole, (std::array<int, 2>{0, 1}));
  EXPECT_DOUBLE_EQ(t2.holes[1].p_W.x(), 0.012);

  GroundTruth gt;
  gt.seed = 9;
  PartTruth p;
  p.hole = {3, 4};
  p.mask_id = 5;
  p.tilt_deg = 7.5;
  p.bbox = {1, 2, 3, 4};
  p.visible_fraction = 0.8;
  p.settled = false;
  gt.parts = {p};
  WriteGroundTruth(dir + "/gt.json", gt);
  const GroundTruth gt2 = ReadGroundTruth(dir + "/gt.json");
  ASSERT_EQ(gt2.parts.size(), 1u);
  EXPECT_EQ(gt2.seed, 9);
  EXPECT_EQ(gt2.parts[0].hole, p.hole);
  EXPECT_EQ(gt2.parts[0].bbox, p.bbox);
  EXPECT_DOUBLE_EQ(gt2.parts[0].tilt_deg, 7.5);
  EXPECT_FALSE(gt2.parts[0].settled);
}

}  // namespace
}  // namespace traytwin::perception

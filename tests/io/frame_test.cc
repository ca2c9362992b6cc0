#include "perception/frame.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <regex>

#include "common/errors.h"
#include "common/json_io.h"
#include "io/frame_io.h"
#include "io/ground_truth_io.h"
#include "io/tray_prior_io.h"
#include "perception/depth_to_cloud.h"
#include "perception/ground_truth.h"
#include "perception/segmentation.h"
#include "perception/tray_prior.h"
#include "tests/common/input_errors.h"

namespace traytwin::io {

using perception::BackProject;
using perception::Frame;
using perception::GroundTruth;
using perception::IntrinsicsFromFovy;
using perception::kMaxFocalPx;
using perception::PartTruth;
using perception::SegmentationOptions;
using perception::TrayPrior;
using perception::VirtualBoxesFootprint;
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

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
    EXPECT_TRUE(std::regex_search(
        e.what(), std::regex(R"(depth\.png: is 10x10 but camera\.json says 64x48)")))
        << e.what();
  }
  cv::imwrite(dir + "/depth.png", cv::Mat(48, 64, CV_8UC1, cv::Scalar(1)));
  EXPECT_THROW(ReadFrame(dir), InputError);
  std::ofstream(dir + "/camera.json") << "{\"width\": 64}";
  try {
    ReadFrame(dir);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_TRUE(std::regex_search(e.what(), std::regex(R"(camera\.json: height: missing)")))
        << e.what();
  }
}

// The 26 bytes a PNG opens with: signature, IHDR's length and type, width, height, bit depth and
// colour type (the rest of IHDR, its CRC and the image data do not follow).
std::string PngHeaderClaiming(uint32_t width, uint32_t height, int bit_depth, int colour_type) {
  std::string b = "\x89PNG\r\n\x1a\n";
  b += std::string("\0\0\0\x0d", 4) + "IHDR";
  for (const uint32_t v : {width, height}) {
    for (int k = 3; k >= 0; --k) b += static_cast<char>((v >> (8 * k)) & 0xff);
  }
  b += static_cast<char>(bit_depth);
  b += static_cast<char>(colour_type);
  return b;
}

TEST(Frame, AnImagesSizeAndTypeAreCheckedFromItsHeaderBeforeDecoding) {
  const std::string dir = TempDir("header");
  WriteFrame(dir, SmallFrame());
  // a header claiming 32832 x 24624 pixels: decoding would allocate 2.4 GB as colour
  std::ofstream(dir + "/rgb.png", std::ios::binary) << PngHeaderClaiming(32832, 24624, 16, 0);
  EXPECT_THAT(test_files::ErrorOf([&] { ReadFrame(dir); }),
              HasSubstr("rgb.png: is 32832x24624 but camera.json says 64x48"));
  EXPECT_THAT(test_files::ErrorOf([&] {
                ReadImageFile(dir + "/rgb.png", cv::IMREAD_COLOR, CV_8UC3, "an 8-bit colour image");
              }),
              HasSubstr("rgb.png: is 32832x24624; each side must be in [1, 16384] px"));
  std::ofstream(dir + "/rgb.png", std::ios::binary) << PngHeaderClaiming(0, 48, 8, 2);
  EXPECT_THAT(test_files::ErrorOf([&] {
                ReadImageFile(dir + "/rgb.png", cv::IMREAD_COLOR, CV_8UC3, "an 8-bit colour image");
              }),
              HasSubstr("rgb.png: is 0x48; each side must be in [1, 16384] px"));
  // the right size but cut short after the header
  std::ofstream(dir + "/rgb.png", std::ios::binary) << PngHeaderClaiming(64, 48, 8, 2);
  EXPECT_THAT(test_files::ErrorOf([&] { ReadFrame(dir); }),
              HasSubstr("rgb.png: cannot be read as an image"));
  std::ofstream(dir + "/rgb.png", std::ios::binary) << "P6 64 48 255\n";
  EXPECT_THAT(test_files::ErrorOf([&] { ReadFrame(dir); }),
              HasSubstr("rgb.png: is not a PNG image"));
  // depth must be 16-bit grey: an 8-bit or a colour 16-bit PNG is refused by its header
  WriteFrame(dir, SmallFrame());
  cv::imwrite(dir + "/depth.png", cv::Mat(48, 64, CV_8UC1, cv::Scalar(1)));
  EXPECT_THAT(test_files::ErrorOf([&] { ReadFrame(dir); }),
              HasSubstr("depth.png: must be a 16-bit single-channel image"));
  cv::imwrite(dir + "/depth.png", cv::Mat(48, 64, CV_16UC3, cv::Scalar(1, 2, 3)));
  EXPECT_THAT(test_files::ErrorOf([&] { ReadFrame(dir); }),
              HasSubstr("depth.png: must be a 16-bit single-channel image"));
}

// A 1 x 2 tray.
TrayPrior SmallTray() {
  TrayPrior t;
  t.rows = 1;
  t.cols = 2;
  t.pitch = 0.024;
  t.hole_diameter = 0.014;
  t.hole_depth = 0.015;
  t.holes = {{{0, 0}, {-0.012, 0, 0}}, {{0, 1}, {0.012, 0, 0}}};
  return t;
}

TEST(Frame, TrayPriorAndGroundTruthRoundTrip) {
  const std::string dir = TempDir("json");
  fs::create_directories(dir);
  const TrayPrior t = SmallTray();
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
  p.top_W = Eigen::Vector3d(0, 0, 0.015);
  p.bottom_W = Eigen::Vector3d(0, 0, -0.015);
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

// The message of the InputError that `read` throws for a file at `path` holding `text`.
std::string ErrorOfFile(const std::string& path, const std::string& text,
                        const std::function<void()>& read) {
  fs::remove(path);
  std::ofstream(path) << text;
  return test_files::ErrorOf(read);
}

// tray.json of SmallTray().
nlohmann::json TrayJson() {
  TrayPrior t = SmallTray();
  t.thickness = 0.02;
  const std::string path = TempDir("tray_template.json");
  WriteTrayPrior(path, t);
  return ReadJsonFile(path);
}

TEST(Frame, TrayJsonValuesAreChecked) {
  const std::string path = TempDir("tray.json");
  const auto error = [&](const nlohmann::json& j) {
    return ErrorOfFile(path, j.dump(), [&] { ReadTrayPrior(path); });
  };
  EXPECT_EQ(error(TrayJson()), "no error");
  nlohmann::json j = TrayJson();
  j["holes"][1]["row"] = 99;
  EXPECT_THAT(error(j), HasSubstr("tray.json: holes[1].row: 99 is out of range; allowed [0, 0]"));
  j = TrayJson();
  j["pitch"] = 0;
  EXPECT_THAT(error(j), HasSubstr("tray.json: pitch: 0 is out of range; allowed (0, 1] m"));
  j = TrayJson();
  j["hole_diameter"] = -0.01;
  EXPECT_THAT(error(j),
              HasSubstr("tray.json: hole_diameter: -0.01 is out of range; allowed (0, 0.024) m"));
  j["hole_diameter"] = 0.03;  // wider than the pitch
  EXPECT_THAT(error(j), HasSubstr("hole_diameter: 0.03 is out of range; allowed (0, 0.024) m"));
  j = TrayJson();
  j["hole_depth"] = 0.025;
  EXPECT_THAT(
      error(j),
      HasSubstr(
          "tray.json: hole_depth: a blind hole 0.025 m deep does not fit a 0.02 m thick tray"));
  j = TrayJson();
  j["rows"] = 0;
  EXPECT_THAT(error(j), HasSubstr("tray.json: rows: 0 is out of range; allowed [1, 256]"));
  j["rows"] = 100000000000;
  EXPECT_THAT(error(j), HasSubstr("rows: 100000000000 is out of range"));
  j = TrayJson();
  j["holes"][1]["col"] = 0;
  EXPECT_THAT(error(j),
              HasSubstr("tray.json: holes[1]: hole [0, 0] is listed twice (first at holes[0])"));
  j = TrayJson();
  j["holes"][1]["p_W"] = {1, "x", 2};
  EXPECT_THAT(error(j), HasSubstr("tray.json: holes[1].p_W: expected an array of 3 numbers"));
  EXPECT_THAT(ErrorOfFile(path, R"({"rows": 1, "rows": 2})", [&] { ReadTrayPrior(path); }),
              HasSubstr("tray.json: rows: duplicate key"));
  EXPECT_THAT(ErrorOfFile(path, R"({"rows": 1e400})", [&] { ReadTrayPrior(path); }),
              HasSubstr("tray.json: not valid JSON"));
}

TEST(Frame, CameraIntrinsicsHavePhysicalRanges) {
  const std::string dir = TempDir("camera");
  WriteFrame(dir, SmallFrame());
  const std::string path = dir + "/camera.json";
  const nlohmann::json good = ReadJsonFile(path);
  const auto error = [&](const char* key, const nlohmann::json& value) {
    nlohmann::json j = good;
    j[key] = value;
    return ErrorOfFile(path, j.dump(), [&] { ReadFrame(dir); });
  };
  EXPECT_THAT(error("fx", 1e308),
              HasSubstr("camera.json: fx: 1e+308 is out of range; allowed [1, 1000000] px"));
  EXPECT_THAT(error("fy", 0.5),
              HasSubstr("camera.json: fy: 0.5 is out of range; allowed [1, 1000000] px"));
  EXPECT_THAT(error("cx", 500),
              HasSubstr("camera.json: cx: 500 is out of range; allowed [-32, 96] px"));
  EXPECT_THAT(error("width", 100000),
              HasSubstr("camera.json: width: 100000 is out of range; allowed [1, 16384]"));
  EXPECT_THAT(error("depth_scale", 0),
              HasSubstr("camera.json: depth_scale: 0 is out of range; allowed [1e-06, 1] m"));
  EXPECT_THAT(error("fx", std::string(500, '9')), HasSubstr("fx: expected a number, got \"999"));
  EXPECT_THAT(error("fx", std::string(500, '9')), ::testing::Not(HasSubstr(std::string(41, '9'))));
}

TEST(Frame, FilesThatAreNoRegularFilesAreRefusedWithoutWaiting) {
  const std::string dir = TempDir("fifo");
  WriteFrame(dir, SmallFrame());
  fs::remove(dir + "/camera.json");
  ASSERT_EQ(::mkfifo((dir + "/camera.json").c_str(), 0600), 0);
  EXPECT_THAT(test_files::ErrorWithoutBlocking(dir + "/camera.json", [&] { ReadFrame(dir); }),
              HasSubstr("camera.json: not a regular file (a FIFO)"));
  WriteCameraJson(dir + "/camera.json.new", SmallFrame().camera);
  fs::rename(dir + "/camera.json.new", dir + "/camera.json");
  fs::remove(dir + "/rgb.png");
  ASSERT_EQ(::mkfifo((dir + "/rgb.png").c_str(), 0600), 0);
  EXPECT_THAT(test_files::ErrorWithoutBlocking(dir + "/rgb.png", [&] { ReadFrame(dir); }),
              HasSubstr("rgb.png: not a regular file (a FIFO)"));
}

TEST(Frame, GroundTruthHolesAreInsideTheTrayAndListedOnce) {
  const std::string path = TempDir("gt.json");
  GroundTruth gt;
  PartTruth p;
  p.top_W = Eigen::Vector3d(0, 0, 0.015);
  p.bottom_W = Eigen::Vector3d(0, 0, -0.015);
  p.hole = {0, 1};
  p.mask_id = 1;
  gt.parts = {p};
  p.hole = {0, 0};
  p.mask_id = 2;
  gt.parts.push_back(p);
  WriteGroundTruth(path, gt);
  const nlohmann::json good = ReadJsonFile(path);
  const TrayPrior tray = SmallTray();
  const auto error = [&](const nlohmann::json& j) {
    return ErrorOfFile(path, j.dump(), [&] { ReadGroundTruth(path, &tray); });
  };
  EXPECT_EQ(error(good), "no error");
  nlohmann::json j = good;
  j["parts"][1]["hole"] = {0, 1};
  EXPECT_THAT(
      error(j),
      HasSubstr("gt.json: parts[1].hole: hole [0, 1] is listed twice (first at parts[0].hole)"));
  j = good;
  j["parts"][1]["hole"] = {3, 1};
  EXPECT_THAT(
      error(j),
      HasSubstr(
          "gt.json: parts[1].hole: hole [3, 1] is outside the 1 x 2 tray; rows 0-0, cols 0-1"));
  j = good;
  j["parts"][1]["mask_id"] = 1;
  EXPECT_THAT(error(j),
              HasSubstr("gt.json: parts[1].mask_id: 1 is given twice (first at parts[0].mask_id)"));
  j = good;
  j["parts"][0]["visible_fraction"] = 1.5;
  EXPECT_THAT(error(j),
              HasSubstr("gt.json: parts[0].visible_fraction: 1.5 is out of range; allowed [0, 1]"));
  j = good;
  j["parts"][0]["axis_W"] = {0, 0, 2};
  EXPECT_THAT(error(j), HasSubstr("gt.json: parts[0].axis_W: must be a unit vector"));
  j = good;
  j["parts"][0]["bbox"] = {5, 2, 3, 4};
  EXPECT_THAT(error(j), HasSubstr("gt.json: parts[0].bbox: expected [x0, y0, x1, y1]"));
}

TEST(Frame, VirtualBoxFootprintOfAHugeFocalLengthIsClampedToTheImage) {
  // the image overflows int many times over; the footprint must still be the image itself
  for (const double f : {kMaxFocalPx, 1e308}) {
    Frame frame = SmallFrame();
    frame.camera.intrinsics.fx = frame.camera.intrinsics.fy = f;
    frame.camera.X_WC = Eigen::Isometry3d::Identity();
    TrayPrior tray;
    tray.hole_depth = 0.015;
    tray.X_WT.translation() = Eigen::Vector3d(0, 0, 0.5);
    tray.holes = {{{0, 0}, {0.001, 0.001, 0.5}}};
    const cv::Rect box = VirtualBoxesFootprint(frame, tray, PartDims{}, SegmentationOptions{}, 0);
    EXPECT_EQ(box, cv::Rect(0, 0, 64, 48)) << f;
  }
}

}  // namespace
}  // namespace traytwin::io

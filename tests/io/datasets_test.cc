// The dataset exports: each format read back gives what was written; RLE; augmentation keeps
// every label true to the image.

#include "io/datasets.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "common/errors.h"
#include "common/rng.h"
#include "io/detection_metrics.h"

namespace traytwin::io {

using perception::CameraInfo;
using perception::CameraIntrinsics;
using perception::Detection;
namespace {

namespace fs = std::filesystem;

constexpr int kW = 320, kH = 240;

CameraInfo TestCamera() {
  CameraInfo c;
  c.intrinsics = {kW, kH, 300.0, 300.0, 159.5, 119.5};
  c.depth_scale = 1e-4;
  c.X_WC = Eigen::Translation3d(0.01, -0.02, 0.5) *
           Eigen::AngleAxisd(3.0, Eigen::Vector3d(1, 0.1, 0).normalized());
  return c;
}

// Parts: 10 mm x 30 mm cylinders standing in front of the camera; each drawn as its projected
// outline (a filled polygon of the rim points), the nearer hiding the farther.
LabelledImage SyntheticImage(uint64_t seed) {
  Rng rng(seed);
  LabelledImage im;
  im.camera = TestCamera();
  im.rgb = cv::Mat(kH, kW, CV_8UC3, cv::Scalar(150, 155, 160));
  im.depth = cv::Mat(kH, kW, CV_16UC1, cv::Scalar(5000));
  cv::Mat ids(kH, kW, CV_16UC1, cv::Scalar(0));
  const int n = 6;
  for (int i = 0; i < n; ++i) {
    LabelledPart p;
    // drawn one by one: the order of a call's arguments is the compiler's choice
    const Eigen::Vector3d at{rng.Uniform(-0.1, 0.1), rng.Uniform(-0.07, 0.07),
                             rng.Uniform(0.4, 0.48)};
    const double tip = rng.Uniform(-0.3, 0.3);
    const double yaw = rng.Uniform(0, 6.28);
    p.X_CP = Eigen::Translation3d(at) * Eigen::AngleAxisd(tip, Eigen::Vector3d::UnitX()) *
             Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ());
    std::vector<cv::Point> outline;
    for (int k = 0; k < 32; ++k) {
      const double a = 2 * 3.14159265358979 * k / 32;
      for (double z : {-0.015, 0.015}) {
        const Eigen::Vector3d q =
            p.X_CP * Eigen::Vector3d(0.005 * std::cos(a), 0.005 * std::sin(a), z);
        const Eigen::Vector2d px = im.camera.intrinsics.Project(q);
        outline.emplace_back(std::lround(px.x()), std::lround(px.y()));
      }
    }
    std::vector<cv::Point> hull;
    cv::convexHull(outline, hull);
    cv::Mat whole(kH, kW, CV_8UC1, cv::Scalar(0));
    cv::fillConvexPoly(whole, hull, cv::Scalar(255));
    p.box_obj = cv::boundingRect(whole);
    p.mask_obj = whole(p.box_obj) != 0;
    im.parts.push_back(p);
  }
  // paint far to near
  std::vector<int> order(n);
  for (int i = 0; i < n; ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return im.parts[a].X_CP.translation().z() > im.parts[b].X_CP.translation().z();
  });
  for (int i : order) {
    LabelledPart& p = im.parts[i];
    ids(p.box_obj).setTo(i + 1, p.mask_obj);
    im.rgb(p.box_obj).setTo(cv::Scalar(20, 20, 25), p.mask_obj);
    im.depth(p.box_obj).setTo(static_cast<int>(p.X_CP.translation().z() / 1e-4), p.mask_obj);
  }
  im.depth(cv::Rect(0, 0, 40, 40)) = 0;  // a patch without depth
  for (int i = 0; i < n; ++i) {
    LabelledPart& p = im.parts[i];
    const cv::Mat visible = ids == i + 1;
    p.box_visib = cv::boundingRect(visible);
    p.mask_visib = p.box_visib.empty() ? cv::Mat() : cv::Mat(visible(p.box_visib));
    p.px_count_valid = ValidDepthPixels(p.box_obj, p.mask_obj, im.depth);
  }
  return im;
}

DatasetModel TestModel() { return {CylinderMesh(0.005, 0.03), true}; }

fs::path Scratch(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("traytwin_datasets_test_" + name);
  fs::remove_all(p);
  return p;
}

bool SameMask(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && (a.empty() || cv::countNonZero((a != 0) != (b != 0)) == 0);
}

std::vector<LabelledImage> WriteAndRead(DatasetFormat format,
                                        const std::vector<LabelledImage>& images) {
  const fs::path dir = Scratch(DatasetFormatName(format));
  auto writer = MakeDatasetWriter(format, dir.string(), TestModel());
  for (const auto& im : images) writer->Add(im);
  writer->Finish();
  return ReadDataset(format, dir.string());
}

std::vector<LabelledImage> TwoImages() { return {SyntheticImage(1), SyntheticImage(2)}; }

// Only parts that show are labelled in VOC and COCO.
std::vector<const LabelledPart*> Shown(const LabelledImage& im) {
  std::vector<const LabelledPart*> out;
  for (const auto& p : im.parts)
    if (!p.box_visib.empty()) out.push_back(&p);
  return out;
}

TEST(Datasets, SyntheticImagesHaveOccludedParts) {
  // the round trips below are only worth something if visible and whole masks differ
  int occluded = 0;
  for (const auto& im : TwoImages()) {
    for (const auto& p : im.parts) occluded += p.PixelsVisible() < p.PixelsAll();
  }
  EXPECT_GE(occluded, 1);
}

TEST(Datasets, VocRoundTripGivesTheBoxes) {
  const auto written = TwoImages();
  const auto read = WriteAndRead(DatasetFormat::kVoc, written);
  ASSERT_EQ(read.size(), written.size());
  for (size_t i = 0; i < read.size(); ++i) {
    EXPECT_EQ(cv::norm(read[i].rgb, written[i].rgb, cv::NORM_INF), 0);
    const auto shown = Shown(written[i]);
    ASSERT_EQ(read[i].parts.size(), shown.size());
    for (size_t k = 0; k < shown.size(); ++k)
      EXPECT_EQ(read[i].parts[k].box_visib, shown[k]->box_visib);
  }
}

// The devkit's image sets: runs of train + val + test indices, trainval = train and val.
TEST(Datasets, VocImageSetsAreTheDevkitsSplitByIndex) {
  const fs::path dir = Scratch("voc_split");
  auto writer = MakeDatasetWriter(DatasetFormat::kVoc, dir.string(), TestModel(), {2, 1, 1});
  const LabelledImage im = SyntheticImage(1);
  for (int i = 0; i < 9; ++i) writer->Add(im);
  writer->Finish();
  auto list = [&](const char* name) {
    std::ifstream in(dir / "ImageSets" / "Main" / name);
    std::string all, line;
    while (std::getline(in, line)) all += line + " ";
    return all;
  };
  EXPECT_EQ(list("train.txt"), "000000 000001 000004 000005 000008 ");
  EXPECT_EQ(list("val.txt"), "000002 000006 ");
  EXPECT_EQ(list("test.txt"), "000003 000007 ");
  EXPECT_EQ(list("trainval.txt"), "000000 000001 000002 000004 000005 000006 000008 ");
  EXPECT_FALSE(fs::exists(dir / "ImageSets" / "Main" / "default.txt"));
  EXPECT_EQ(ReadDataset(DatasetFormat::kVoc, dir.string()).size(), 9u);
}

TEST(Datasets, VocSplitIsParsedOrRefusedNamingTheFlag) {
  const VocSplit s = ParseVocSplit("7:2:1");
  EXPECT_EQ(s.train, 7);
  EXPECT_EQ(s.val, 2);
  EXPECT_EQ(s.test, 1);
  EXPECT_EQ(ParseVocSplit("1:0:0").train, 1);
  for (const char* bad : {"0:1:1", "8:1", "8:1:1:1", "a:1:1", "8:-1:1", "8:1:1001", "", "8::1"}) {
    try {
      ParseVocSplit(bad);
      ADD_FAILURE() << bad;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("--voc-split: '" + std::string(bad) +
                                           "' is not TRAIN:VAL:TEST"),
                std::string::npos)
          << e.what();
    }
  }
}

TEST(Datasets, CocoRoundTripGivesTheBoxesAndMasks) {
  const auto written = TwoImages();
  const auto read = WriteAndRead(DatasetFormat::kCoco, written);
  ASSERT_EQ(read.size(), written.size());
  for (size_t i = 0; i < read.size(); ++i) {
    const auto shown = Shown(written[i]);
    ASSERT_EQ(read[i].parts.size(), shown.size());
    for (size_t k = 0; k < shown.size(); ++k) {
      EXPECT_EQ(read[i].parts[k].box_visib, shown[k]->box_visib);
      EXPECT_TRUE(SameMask(read[i].parts[k].mask_visib, shown[k]->mask_visib));
    }
  }
}

TEST(Datasets, BopRoundTripGivesPosesBoxesMasksCameraAndDepth) {
  const auto written = TwoImages();
  const auto read = WriteAndRead(DatasetFormat::kBop, written);
  ASSERT_EQ(read.size(), written.size());
  for (size_t i = 0; i < read.size(); ++i) {
    const CameraInfo &a = read[i].camera, &b = written[i].camera;
    EXPECT_DOUBLE_EQ(a.intrinsics.fx, b.intrinsics.fx);
    EXPECT_DOUBLE_EQ(a.intrinsics.cy, b.intrinsics.cy);
    EXPECT_NEAR(a.depth_scale, b.depth_scale, 1e-12);
    // the poses are written in millimetres with JSON's full precision: nanometres survive
    EXPECT_LT((a.X_WC.matrix() - b.X_WC.matrix()).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_EQ(cv::norm(read[i].depth, written[i].depth, cv::NORM_INF), 0);
    ASSERT_EQ(read[i].parts.size(), written[i].parts.size());
    for (size_t k = 0; k < read[i].parts.size(); ++k) {
      const LabelledPart &r = read[i].parts[k], &w = written[i].parts[k];
      EXPECT_LT((r.X_CP.matrix() - w.X_CP.matrix()).cwiseAbs().maxCoeff(), 1e-9);
      EXPECT_EQ(r.box_obj, w.box_obj);
      EXPECT_EQ(r.box_visib, w.box_visib);
      EXPECT_TRUE(SameMask(r.mask_obj, w.mask_obj));
      EXPECT_TRUE(SameMask(r.mask_visib, w.mask_visib));
      EXPECT_EQ(r.px_count_valid, w.px_count_valid);
    }
  }
}

TEST(Datasets, BopModelInfoDescribesTheModelInMillimetres) {
  const fs::path dir = Scratch("bop_model");
  MakeDatasetWriter(DatasetFormat::kBop, dir.string(), TestModel())->Finish();
  std::ifstream in(dir / "models" / "models_info.json");
  nlohmann::json j;
  in >> j;
  // diameter of a 10 x 30 mm cylinder: sqrt(10^2 + 30^2) = 31.62 mm
  EXPECT_NEAR(j["1"]["diameter"].get<double>(), 31.62, 0.01);
  EXPECT_NEAR(j["1"]["size_z"].get<double>(), 30.0, 1e-6);
  EXPECT_EQ(j["1"]["symmetries_continuous"][0]["axis"], nlohmann::json({0, 0, 1}));
}

TEST(Datasets, RleRoundTripsAndIsColumnMajor) {
  cv::Mat m(4, 3, CV_8UC1, cv::Scalar(0));
  m.at<uint8_t>(1, 0) = 255;  // column 0, row 1
  m.at<uint8_t>(0, 1) = 255;  // column 1, row 0
  // column-major: 0 (1,0) -> index 1; (0,1) -> index 4
  EXPECT_EQ(EncodeRle(m), (std::vector<int>{1, 1, 2, 1, 7}));
  EXPECT_TRUE(SameMask(DecodeRle(EncodeRle(m), 4, 3), m));
  EXPECT_THROW(DecodeRle({5, 20}, 4, 3), InputError);
}

TEST(Datasets, AugmentedRotationTurnsPosesWithTheImage) {
  const LabelledImage im = SyntheticImage(3);
  Rng rng(7);
  AugmentOptions o;
  o.max_rotation = 0.5;
  const LabelledImage aug = Augment(im, o, rng);
  ASSERT_EQ(aug.parts.size(), im.parts.size());
  const CameraIntrinsics& k = im.camera.intrinsics;
  for (size_t i = 0; i < im.parts.size(); ++i) {
    // the part's centre projects inside its turned silhouette, near its middle
    const Eigen::Vector2d c = k.Project(aug.parts[i].X_CP.translation());
    const cv::Rect& box = aug.parts[i].box_obj;
    ASSERT_FALSE(box.empty());
    EXPECT_TRUE(box.contains(cv::Point(std::lround(c.x()), std::lround(c.y())))) << "part " << i;
    // a turn keeps areas: silhouettes within a few per cent (pixel rounding at the outline)
    EXPECT_NEAR(aug.parts[i].PixelsAll(), im.parts[i].PixelsAll(),
                0.08 * im.parts[i].PixelsAll() + 4);
    // the part stays where it is in the world: only the camera turned
    const Eigen::Isometry3d before = im.camera.X_WC * im.parts[i].X_CP;
    const Eigen::Isometry3d after = aug.camera.X_WC * aug.parts[i].X_CP;
    EXPECT_LT((before.matrix() - after.matrix()).cwiseAbs().maxCoeff(), 1e-12);
  }
  EXPECT_GT(cv::norm(aug.rgb, im.rgb, cv::NORM_L1), 0);
}

TEST(Datasets, UnknownFormatIsRefusedWithTheChoices) {
  try {
    ParseDatasetFormat("yolo");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("voc, coco, bop"), std::string::npos) << e.what();
  }
}

TEST(DetectionMetrics, AveragePrecisionOfAKnownRanking) {
  // truths A, B; detections: 0.9 on A (hit), 0.8 nowhere (miss), 0.7 on B (hit):
  // precision 1 at recall 0.5, 2/3 at recall 1 -> AP = 0.5 * 1 + 0.5 * 2/3
  DetectionMetrics m(0.75);
  const std::vector<cv::Rect> truth{{0, 0, 10, 10}, {50, 50, 10, 10}};
  std::vector<Detection> d(3);
  d[0].box = {0, 0, 10, 10};
  d[0].score = 0.9;
  d[1].box = {100, 100, 10, 10};
  d[1].score = 0.8;
  d[2].box = {51, 51, 10, 10};
  d[2].score = 0.7;
  m.Add(d, truth, {false, false});
  const DetectionScores s = m.Scores();
  EXPECT_NEAR(s.ap50, 0.5 + 0.5 * 2.0 / 3.0, 1e-12);
  EXPECT_EQ(s.detections, 2);  // at or above 0.75
  EXPECT_NEAR(s.recall, 0.5, 1e-12);
  EXPECT_NEAR(s.precision, 0.5, 1e-12);
}

TEST(DetectionMetrics, DifficultTruthsCountNeitherWay) {
  DetectionMetrics m(0.0);
  std::vector<Detection> d(1);
  d[0].box = {0, 0, 10, 10};
  d[0].score = 0.9;
  m.Add(d, {{0, 0, 10, 10}, {50, 50, 10, 10}}, {true, false});
  const DetectionScores s = m.Scores();
  EXPECT_EQ(s.truths, 1);
  EXPECT_EQ(s.detections, 0);
  EXPECT_EQ(s.ap50, 0.0);
}

}  // namespace
}  // namespace traytwin::io

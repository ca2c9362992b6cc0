// The learned detector and the datasets, through the command line as a user runs them:
// the committed ONNX model finds the parts of frames it was not trained on; a missing or
// broken model is refused with a message naming the file; each export format, read back,
// gives the boxes and poses of the ground truth `traytwin render` writes for the same seed.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>

#include "common/json_io.h"
#include "io/datasets.h"
#include "io/detection_metrics.h"
#include "io/ground_truth_io.h"
#include "perception/ground_truth.h"
#include "tests/apps/cli_helpers.h"

namespace traytwin {
namespace {

namespace fs = std::filesystem;
using cli_test::CliRun;
using cli_test::Scratch;
using cli_test::Slurp;
using cli_test::Traytwin;

// A copy of the default scene whose onnx detector loads `model`.
fs::path SceneWithModel(const fs::path& dir, const std::string& model) {
  const fs::path scene = dir / "scene.yaml";
  std::ofstream(scene) << Slurp(fs::path(TRAYTWIN_SOURCE_DIR) / "scenes/default.yaml")
                       << "\nperception:\n  detector:\n    onnx:\n      model: " << model << "\n";
  return scene;
}

TEST(Detector, OnnxModelFindsThePartsOfHeldOutFrames) {
  const fs::path dir = Scratch("detect_eval");
  const CliRun r =
      Traytwin("detect-eval --scene scenes/default.yaml --images 2 --detector onnx --out " +
                   (dir / "eval.json").string(),
               dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = ReadJsonFile((dir / "eval.json").string());
  const nlohmann::json& onnx = j["detectors"]["onnx"];
  EXPECT_EQ(onnx["truths"].get<int>(), 128);
  // boxes decoded a cell or a scale off miss IoU 0.5 on 10 x 15 pixel parts: recall collapses
  EXPECT_GE(onnx["recall"].get<double>(), 0.95) << r.out;
  EXPECT_GE(onnx["map50"].get<double>(), 0.9) << r.out;
  EXPECT_GE(onnx["precision"].get<double>(), 0.9) << r.out;
  EXPECT_NE(r.out.find("onnx"), std::string::npos);
}

TEST(Detector, OnnxDetectorFeedsPerceptionEveryPart) {
  const fs::path dir = Scratch("perceive_onnx");
  const std::string frame = (dir / "frame").string();
  ASSERT_EQ(Traytwin("render --scene scenes/default.yaml --seed 3 --out " + frame, dir).status, 0);
  const CliRun p =
      Traytwin("perceive --frame " + frame + " --scene scenes/default.yaml --detector onnx", dir);
  ASSERT_EQ(p.status, 0) << p.err;
  const CliRun e = Traytwin("eval --frame " + frame + " --poses " + frame + "/poses.json", dir);
  ASSERT_EQ(e.status, 0) << e.err;
  const nlohmann::json j = ReadJsonFile(frame + "/eval.json");
  EXPECT_EQ(j["detector"], "onnx");
  // with the virtual boxes of the hole array united with the detections, none is lost
  EXPECT_TRUE(std::regex_search(e.out, std::regex(R"(64 present, 64 found)"))) << e.out;
}

TEST(Detector, MissingOrBrokenModelIsRefusedNamingTheFile) {
  const fs::path dir = Scratch("bad_model");
  const CliRun missing =
      Traytwin("detect-eval --scene " +
                   SceneWithModel(dir, (dir / "nowhere.onnx").string()).string() + " --images 1",
               dir);
  EXPECT_EQ(missing.status, 2);
  EXPECT_TRUE(std::regex_search(missing.err, std::regex(R"(nowhere\.onnx: .*no such file)")))
      << missing.err;

  // bytes that are no ONNX model, with a valid description beside them
  const fs::path shipped = fs::path(TRAYTWIN_SOURCE_DIR) / "assets/models/part_ssd.json";
  fs::copy_file(shipped, dir / "broken.json");
  std::ofstream(dir / "broken.onnx") << "not a model";
  const CliRun broken =
      Traytwin("detect-eval --scene " +
                   SceneWithModel(dir, (dir / "broken.onnx").string()).string() + " --images 1",
               dir);
  EXPECT_EQ(broken.status, 2);
  EXPECT_TRUE(std::regex_search(
      broken.err, std::regex(R"(broken\.onnx: not an ONNX model OpenCV's DNN module can load)")))
      << broken.err;

  // a model without its description cannot be decoded
  fs::copy_file(fs::path(TRAYTWIN_SOURCE_DIR) / "assets/models/part_ssd.onnx", dir / "bare.onnx");
  const CliRun bare =
      Traytwin("detect-eval --scene " + SceneWithModel(dir, (dir / "bare.onnx").string()).string() +
                   " --images 1",
               dir);
  EXPECT_EQ(bare.status, 2);
  EXPECT_TRUE(std::regex_search(bare.err, std::regex(R"(bare\.json: no such file)"))) << bare.err;
  const CliRun unknown =
      Traytwin("detect-eval --scene scenes/default.yaml --images 1 --detector yolo", dir);
  EXPECT_EQ(unknown.status, 2);
  EXPECT_TRUE(std::regex_search(
      unknown.err, std::regex(R"(--detector: 'yolo' is not one of: classical, oracle, onnx, all)")))
      << unknown.err;
}

perception::GroundTruth RenderTruth(const fs::path& dir, int seed) {
  const std::string frame = (dir / "frame").string();
  const CliRun r = Traytwin(
      "render --scene scenes/default.yaml --seed " + std::to_string(seed) + " --out " + frame, dir);
  EXPECT_EQ(r.status, 0) << r.err;
  return io::ReadGroundTruth(frame + "/gt.json");
}

TEST(Detector, EachExportFormatReadsBackAsTheRenderedGroundTruth) {
  const fs::path dir = Scratch("dataset_formats");
  const perception::GroundTruth gt = RenderTruth(dir, 5);
  const std::vector<cv::Rect> truth = io::VisibleBoxes(gt);
  ASSERT_EQ(truth.size(), 64u);
  for (const char* format : {"voc", "coco", "bop"}) {
    SCOPED_TRACE(format);
    const fs::path out = dir / format;
    const CliRun r = Traytwin(
        std::string("dataset --scene scenes/default.yaml --images 1 --first-seed 5 --no-randomize "
                    "--format ") +
            format + " --out " + out.string(),
        dir);
    ASSERT_EQ(r.status, 0) << r.err;
    const auto images = io::ReadDataset(io::ParseDatasetFormat(format), out.string());
    ASSERT_EQ(images.size(), 1u);
    std::vector<cv::Rect> boxes;
    for (const auto& p : images[0].parts)
      if (!p.box_visib.empty()) boxes.push_back(p.box_visib);
    EXPECT_EQ(boxes, truth);
    if (std::string(format) == "voc") {
      // one frame: the first of a run, so train (and trainval); val and test are empty
      for (const char* set : {"train", "val", "trainval", "test"})
        EXPECT_TRUE(fs::exists(out / "ImageSets/Main" / (std::string(set) + ".txt"))) << set;
      EXPECT_EQ(fs::file_size(out / "ImageSets/Main/val.txt"), 0u);
    }
    if (std::string(format) != "bop") continue;
    // poses: the model frame in the camera, back in the world, is the part's true pose
    ASSERT_EQ(images[0].parts.size(), gt.parts.size());
    for (size_t k = 0; k < gt.parts.size(); ++k) {
      const Eigen::Isometry3d X_WP = images[0].camera.X_WC * images[0].parts[k].X_CP;
      EXPECT_LT((X_WP.matrix() - gt.parts[k].X_WP.matrix()).cwiseAbs().maxCoeff(), 1e-8)
          << "part " << k;
      // the whole silhouette holds the visible part
      EXPECT_GE(images[0].parts[k].PixelsAll(), images[0].parts[k].PixelsVisible());
      EXPECT_NEAR(images[0].parts[k].VisibleFraction(), gt.parts[k].visible_fraction, 0.02);
    }
    for (const char* file : {"camera.json", "models/models_info.json", "models/obj_000001.ply",
                             "train/000000/scene_camera.json", "train/000000/scene_gt.json",
                             "train/000000/scene_gt_info.json", "train/000000/depth/000000.png"}) {
      EXPECT_TRUE(fs::exists(out / file)) << file;
    }
  }
}

TEST(Dataset, AugmentedCopiesAndAManifest) {
  const fs::path dir = Scratch("dataset_augment");
  const CliRun r = Traytwin(
      "dataset --scene scenes/default.yaml --images 2 --augment 2 --out " + (dir / "d").string(),
      dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json m = ReadJsonFile((dir / "d/dataset.json").string());
  EXPECT_EQ(m["images"].get<int>(), 6);
  EXPECT_EQ(m["first_seed"].get<int>(), 1000);
  EXPECT_EQ(io::ReadDataset(io::DatasetFormat::kCoco, (dir / "d").string()).size(), 6u);
  const CliRun bad =
      Traytwin("dataset --scene scenes/default.yaml --images 0 --out " + (dir / "e").string(), dir);
  EXPECT_EQ(bad.status, 2);
  EXPECT_TRUE(
      std::regex_search(bad.err, std::regex(R"(--images: 0 is out of range; allowed \[1, )")))
      << bad.err;
}

}  // namespace
}  // namespace traytwin

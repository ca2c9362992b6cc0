// traytwin dataset: labelled frames for training detectors and pose estimators elsewhere;
// traytwin detect-eval: mAP@0.5 and recall of the 2D detectors on frames rendered here.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "apps/commands.h"
#include "common/errors.h"
#include "common/input_checks.h"
#include "common/json_io.h"
#include "common/rng.h"
#include "common/timing.h"
#include "common/units.h"
#include "io/datasets.h"
#include "io/detection_metrics.h"
#include "perception/onnx_detector.h"
#include "perception/pipeline.h"
#include "sim/capture.h"
#include "sim/cell.h"
#include "sim/gl_context.h"
#include "sim/layout.h"
#include "sim/scene.h"

namespace traytwin::apps {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

/// Parts showing less than this of their silhouette are VOC's `difficult`: not counted for
/// or against a detector.
constexpr double kDifficultVisibleFraction = 0.25;

/// The scene of one dataset frame: `file` at `seed`, with lighting, tilts, fill and camera
/// placement drawn from the seed when `randomize` (domain randomisation about the scene's own
/// values, so that a detector trained on it meets what sweeps and real cells vary).
sim::Scene FrameScene(const std::string& file, const sim::Scene& base, int seed, bool randomize) {
  if (!randomize) {
    sim::Scene s = base;
    s.seed = seed;
    return s;
  }
  Rng rng(DeriveSeed(static_cast<uint64_t>(seed), static_cast<uint64_t>(RngStream::kDataset)));
  auto scaled = [&](double v, double lo, double hi) {
    return std::clamp(v * rng.Uniform(lo, hi), 0.0, 1.0);
  };
  std::vector<sim::SceneOverride> o;
  o.push_back({"lighting.ambient", Format("%.6g", scaled(base.lighting.ambient, 0.6, 1.4))});
  o.push_back({"lighting.diffuse", Format("%.6g", scaled(base.lighting.diffuse, 0.6, 1.4))});
  o.push_back({"lighting.headlight", Format("%.6g", scaled(base.lighting.headlight, 0.6, 1.4))});
  o.push_back({"tilt.fraction", Format("%.6g", rng.Uniform(0.2, 0.9))});
  const double max_deg = base.tilt.max * 180 / kPi, min_deg = base.tilt.min * 180 / kPi;
  o.push_back({"tilt.max_deg", Format("%.6g", std::max(min_deg, rng.Uniform(0.5, 1.0) * max_deg))});
  if (base.occupancy.filled.empty())
    o.push_back({"occupancy.fill_fraction", Format("%.6g", rng.Uniform(0.6, 1.0))});
  o.push_back(
      {"camera.distance_mm", Format("%.6g", 1e3 * base.camera.distance * rng.Uniform(0.85, 1.2))});
  o.push_back(
      {"camera.tilt_deg",
       Format("%.6g", std::clamp(base.camera.tilt * 180 / kPi + rng.Uniform(-10, 10), 0.0, 40.0))});
  sim::Scene s = sim::LoadSceneWithOverrides(
      file, o, file + ", randomised frame of seed " + std::to_string(seed));
  s.seed = seed;
  return s;
}

struct Rendered {
  sim::Scene scene;
  sim::Capture capture;
  Eigen::Isometry3d X_WC_true;
};

Rendered RenderFrame(const sim::Scene& scene, bool silhouettes) {
  sim::Cell cell(scene);
  const sim::SettleReport settle = cell.Settle();
  sim::Renderer renderer(cell.model());
  Rendered r{scene, sim::CaptureFrame(cell, renderer, &settle, true, silhouettes),
             sim::CameraPose(scene.camera, cell.layout().X_WT)};
  return r;
}

/// A rendered frame with its labels, in the true camera (calibration errors do not apply).
io::LabelledImage Labelled(const Rendered& r) {
  const perception::Frame& f = r.capture.frame;
  io::LabelledImage image;
  image.rgb = f.rgb;
  image.depth = f.depth;
  image.camera = f.camera;
  image.camera.X_WC = r.X_WC_true;
  const Eigen::Isometry3d X_CW = r.X_WC_true.inverse();
  for (size_t k = 0; k < r.capture.truth.parts.size(); ++k) {
    const perception::PartTruth& t = r.capture.truth.parts[k];
    io::LabelledPart p;
    p.X_CP = X_CW * t.X_WP;
    p.box_visib = io::VisibleBox(t);
    if (!p.box_visib.empty()) p.mask_visib = f.mask(p.box_visib) == t.mask_id;
    p.box_obj = r.capture.silhouettes.at(k).box;
    p.mask_obj = r.capture.silhouettes.at(k).mask;
    p.px_count_valid = io::ValidDepthPixels(p.box_obj, p.mask_obj, image.depth);
    image.parts.push_back(std::move(p));
  }
  return image;
}

void CheckCount(int n, const char* key, int lo, int hi) {
  if (n < lo || n > hi) {
    throw InputError("", 0, key,
                     std::to_string(n) + " is out of range; allowed [" + std::to_string(lo) + ", " +
                         std::to_string(hi) + "]");
  }
}

}  // namespace

int Dataset(const DatasetArgs& args) {
  const sim::Scene base = sim::LoadScene(args.scene);
  const io::DatasetFormat format = io::ParseDatasetFormat(args.format);
  const io::VocSplit split = io::ParseVocSplit(args.voc_split);
  CheckCount(args.images, "--images", 1, 1000000);
  CheckCount(args.augment, "--augment", 0, 1000);
  CheckCount(args.first_seed, "--first-seed", 0, 2147483647 - args.images);
  const sim::GlBackend backend = GlBackendFlag(args.gl);

  io::DatasetModel model;
  {
    const sim::Cell cell(base);
    const sim::PartGeometry& g = cell.part_geometry();
    model.mesh = g.mesh ? *g.mesh : CylinderMesh(g.dims.radius, g.dims.length);
  }
  auto writer = io::MakeDatasetWriter(format, args.out, model, split);
  auto gl = sim::GlContext::Create(backend);
  const auto t0 = std::chrono::steady_clock::now();
  int written = 0, boxes = 0;
  for (int i = 0; i < args.images; ++i) {
    const int seed = args.first_seed + i;
    const Rendered r = RenderFrame(FrameScene(args.scene, base, seed, args.randomize), true);
    const io::LabelledImage image = Labelled(r);
    writer->Add(image);
    ++written;
    for (const auto& p : image.parts) boxes += !p.box_visib.empty();
    Rng rng(DeriveSeed(static_cast<uint64_t>(seed), static_cast<uint64_t>(RngStream::kAugment)));
    for (int a = 0; a < args.augment; ++a) {
      const io::LabelledImage copy = io::Augment(image, io::AugmentOptions{}, rng);
      writer->Add(copy);
      ++written;
      for (const auto& p : copy.parts) boxes += !p.box_visib.empty();
    }
    if ((i + 1) % 25 == 0 && i + 1 < args.images) {
      std::printf("  %d/%d frames, %.0f s\n", i + 1, args.images, SecondsSince(t0));
      std::fflush(stdout);
    }
  }
  writer->Finish();
  json manifest = {{"scene", args.scene},
                   {"format", io::DatasetFormatName(format)},
                   {"rendered_frames", args.images},
                   {"first_seed", args.first_seed},
                   {"last_seed", args.first_seed + args.images - 1},
                   {"randomized", args.randomize},
                   {"augmented_copies_per_frame", args.augment},
                   {"images", written},
                   {"boxes", boxes}};
  WriteJsonFile((fs::path(args.out) / "dataset.json").string(), manifest);
  std::printf(
      "traytwin dataset: %d images (%d rendered, seeds %d-%d, %d augmented copies each), %d boxes, "
      "%s format, %.1f s\n  wrote %s/\n",
      written, args.images, args.first_seed, args.first_seed + args.images - 1, args.augment, boxes,
      io::DatasetFormatName(format), SecondsSince(t0), args.out.c_str());
  return kOk;
}

int DetectEval(const DetectEvalArgs& args) {
  const sim::Scene base = sim::LoadScene(args.scene);
  CheckCount(args.images, "--images", 1, 1000000);
  CheckCount(args.first_seed, "--first-seed", 0, 2147483647 - args.images);
  std::vector<perception::DetectorKind> kinds;
  const std::map<std::string, perception::DetectorKind> by_name = {
      {"classical", perception::DetectorKind::kClassical},
      {"oracle", perception::DetectorKind::kOracle},
      {"onnx", perception::DetectorKind::kOnnx}};
  if (args.detector == "all") {
    for (const auto& [name, kind] : by_name) kinds.push_back(kind);
  } else if (by_name.count(args.detector)) {
    kinds.push_back(by_name.at(args.detector));
  } else {
    throw InputError(
        "", 0, "--detector",
        "'" + Excerpt(args.detector) + "' is not one of: classical, oracle, onnx, all");
  }
  const sim::GlBackend backend = GlBackendFlag(args.gl);
  if (!args.out.empty()) CheckOutputFlag("--out", args.out);
  const sim::PartGeometry geometry = sim::ResolvePartGeometry(base.part, base.base_dir);
  const PartDims part{geometry.dims.radius, geometry.dims.length};

  // the learned detector's average precision needs its whole score range: it runs with a low
  // threshold here, and recall and precision are read at its configured one
  constexpr double kRankingThreshold = 0.05;
  std::map<perception::DetectorKind, double> operating;
  for (auto kind : kinds)
    operating[kind] = kind == perception::DetectorKind::kOnnx
                          ? base.perception.detector.onnx.score_threshold
                          : 0.0;
  std::optional<std::array<int, 2>> training_seeds;
  if (std::count(kinds.begin(), kinds.end(), perception::DetectorKind::kOnnx)) {
    training_seeds = perception::ReadOnnxModelInfo(
                         perception::FindModelFile(base.perception.detector.onnx.model))
                         .training_seeds;
  }
  if (training_seeds && args.first_seed <= (*training_seeds)[1] &&
      args.first_seed + args.images - 1 >= (*training_seeds)[0]) {
    std::printf("  warning: seeds %d-%d overlap the model's training seeds %d-%d\n",
                args.first_seed, args.first_seed + args.images - 1, (*training_seeds)[0],
                (*training_seeds)[1]);
  }

  auto gl = sim::GlContext::Create(backend);
  std::map<perception::DetectorKind, io::DetectionMetrics> metrics;
  std::map<perception::DetectorKind, double> seconds;
  // the oracle works from each frame's ground truth; the others are made once
  std::map<perception::DetectorKind, std::unique_ptr<perception::Detector>> detectors;
  for (auto kind : kinds) metrics.emplace(kind, io::DetectionMetrics(operating[kind]));
  for (int i = 0; i < args.images; ++i) {
    const int seed = args.first_seed + i;
    const Rendered r = RenderFrame(FrameScene(args.scene, base, seed, args.randomize), false);
    const std::vector<cv::Rect> truth = io::VisibleBoxes(r.capture.truth);
    std::vector<bool> difficult;
    for (const perception::PartTruth& t : r.capture.truth.parts) {
      if (t.bbox[0] >= 0) difficult.push_back(t.visible_fraction < kDifficultVisibleFraction);
    }
    for (auto kind : kinds) {
      std::unique_ptr<perception::Detector>& detector = detectors[kind];
      if (!detector || kind == perception::DetectorKind::kOracle) {
        perception::DetectorOptions options = base.perception.detector;
        options.kind = kind;
        options.onnx.score_threshold = std::min(options.onnx.score_threshold, kRankingThreshold);
        detector = perception::MakeDetector(options, part, r.capture.tray, &r.capture.truth,
                                            static_cast<uint64_t>(seed));
      }
      const auto t0 = std::chrono::steady_clock::now();
      const std::vector<perception::Detection> found =
          detector->Detect(r.capture.frame, r.capture.tray);
      seconds[kind] += SecondsSince(t0);
      metrics.at(kind).Add(found, truth, difficult);
    }
    if ((i + 1) % 25 == 0 && i + 1 < args.images) {
      std::printf("  %d/%d frames\n", i + 1, args.images);
      std::fflush(stdout);
    }
  }
  std::printf("traytwin detect-eval: %s, %d frames, seeds %d-%d%s\n", args.scene.c_str(),
              args.images, args.first_seed, args.first_seed + args.images - 1,
              args.randomize ? " (randomised)" : "");
  std::printf("  %-10s %7s %7s %9s %6s %10s %9s\n", "detector", "map50", "recall", "precision",
              "boxes", "threshold", "ms/frame");
  json out = {{"scene", args.scene},
              {"images", args.images},
              {"first_seed", args.first_seed},
              {"randomized", args.randomize},
              {"iou", 0.5},
              {"detectors", json::object()}};
  if (training_seeds) out["model_training_seeds"] = *training_seeds;
  for (auto kind : kinds) {
    const io::DetectionScores s = metrics.at(kind).Scores();
    const double ms = 1e3 * seconds[kind] / args.images;
    std::printf("  %-10s %7.4f %7.4f %9.4f %6d %10.2f %9.1f\n", detectors.at(kind)->name(), s.ap50,
                s.recall, s.precision, s.truths, operating[kind], ms);
    out["detectors"][detectors.at(kind)->name()] = {{"map50", s.ap50},
                                                    {"recall", s.recall},
                                                    {"precision", s.precision},
                                                    {"truths", s.truths},
                                                    {"detections", s.detections},
                                                    {"true_positives", s.true_positives},
                                                    {"score_threshold", operating[kind]},
                                                    {"ms_per_frame", ms}};
  }
  if (!args.out.empty()) {
    WriteJsonFile(args.out, out);
    std::printf("  wrote %s\n", args.out.c_str());
  }
  return kOk;
}

}  // namespace traytwin::apps

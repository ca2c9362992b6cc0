// traytwin perceive and traytwin eval: the perception pipeline on a frame directory, and its
// score against the frame's ground truth.

#include <cstdio>
#include <filesystem>
#include <map>
#include <opencv2/imgcodecs.hpp>

#include "apps/commands.h"
#include "apps/frame_tasks.h"
#include "common/errors.h"
#include "common/json_io.h"
#include "io/evaluation.h"
#include "io/frame_io.h"
#include "io/ground_truth_io.h"
#include "io/poses_io.h"
#include "io/tray_prior_io.h"
#include "perception/frame.h"
#include "perception/pipeline.h"
#include "sim/scene.h"

namespace traytwin::apps {

namespace fs = std::filesystem;

namespace {

std::string InFrame(const std::string& dir, const char* name) {
  return (fs::path(dir) / name).string();
}

}  // namespace

int Perceive(const PerceiveArgs& args) {
  const std::string out = args.out.empty() ? InFrame(args.frame, "poses.json") : args.out;
  CheckOutputFlag("--out", out);
  sim::Scene scene = sim::LoadScene(args.scene);
  ApplyDetector(args.detector, &scene.perception.detector);
  const perception::Frame frame = io::ReadFrame(args.frame);
  const perception::TrayPrior tray = io::ReadTrayPrior(InFrame(args.frame, "tray.json"));
  std::optional<perception::GroundTruth> truth;
  if (scene.perception.detector.kind == perception::DetectorKind::kOracle) {
    truth = io::ReadGroundTruth(InFrame(args.frame, "gt.json"));
    if (frame.mask.empty())
      throw InputError(InFrame(args.frame, "mask.png"), 0, "", "the oracle detector needs it");
  }
  const ScenePerception perceived =
      PerceiveWithScene(scene, frame, tray, truth ? &*truth : nullptr, args.frame);
  const perception::FrameResult& result = perceived.result;
  io::WritePoses(out, result, tray, perceived.detector, perceived.part, perceived.mesh_path);

  std::map<std::string, int> by_status;
  for (const auto& r : result.parts) ++by_status[perception::StatusName(r.status)];
  std::printf("traytwin perceive: %s with the %s detector\n", args.frame.c_str(),
              perceived.detector.c_str());
  std::printf("  %zu holes:", result.parts.size());
  for (const auto& [status, n] : by_status) std::printf(" %d %s;", n, status.c_str());
  std::printf(" %zu detections\n", result.detections.size());
  if (result.localised && !result.tray_found.ok) {
    std::printf("    the tray was not found in the frame: %s\n", result.tray_found.reason.c_str());
  } else {
    for (const auto& r : result.parts) {
      if (r.status != perception::PartStatus::kOk &&
          r.status != perception::PartStatus::kNotFound) {
        std::printf("    [%d, %d] %s: %s\n", r.hole[0], r.hole[1], perception::StatusName(r.status),
                    r.reason.c_str());
      }
    }
  }
  if (result.localised && result.tray_found.ok) {
    const perception::TrayLocalisation& f = result.tray_found;
    std::printf(
        "  tray found %.2f mm, %.3f deg from its calibration (1-sigma %.3f mm, %.4f deg); %s's "
        "pose kept\n",
        f.correction_translation.norm() * 1e3, f.correction_angle * 180 / M_PI,
        f.position_sigma * 1e3, f.rotation_sigma * 180 / M_PI,
        result.reference == perception::TrayReference::kTray ? "the tray" : "the camera");
  }
  const auto& t = result.timing_ms;
  std::printf(
      "  %.1f ms (tray %.1f, detection %.1f, segmentation %.1f, coarse %.1f, icp %.1f, outline "
      "%.1f, grasp %.1f)\n",
      t.at("total"), t.at("tray"), t.at("detection"), t.at("segmentation"), t.at("coarse"),
      t.at("icp"), t.at("silhouette"), t.at("grasp"));
  std::printf("  wrote %s\n", out.c_str());
  return kOk;
}

int Evaluate(const EvalArgs& args) {
  const std::string out =
      args.out.empty() ? (fs::path(args.poses).parent_path() / "eval.json").string() : args.out;
  CheckOutputFlag("--out", out);
  // the frame's tray, when it has one, bounds the holes of the poses and the truth
  std::optional<perception::TrayPrior> tray;
  std::error_code ec;
  if (fs::exists(InFrame(args.frame, "tray.json"), ec))
    tray = io::ReadTrayPrior(InFrame(args.frame, "tray.json"));
  const perception::TrayPrior* bounds = tray ? &*tray : nullptr;
  const io::PosesFile poses = io::ReadPoses(args.poses, bounds);
  const perception::GroundTruth truth = io::ReadGroundTruth(InFrame(args.frame, "gt.json"), bounds);
  const perception::ModelCloud model = EvaluationModel(poses.part, poses.mesh_path);
  // MSPD projects through the frame's camera, when the frame has one; VSD needs its depth too
  std::optional<perception::CameraInfo> camera;
  cv::Mat depth;
  TriangleMesh surface;
  std::optional<io::VsdFrame> vsd;
  if (fs::exists(InFrame(args.frame, "camera.json"), ec)) {
    camera = io::ScoringCamera(io::ReadCameraJson(InFrame(args.frame, "camera.json")), truth);
    if (fs::exists(InFrame(args.frame, "depth.png"), ec)) {
      const perception::CameraIntrinsics& K = camera->intrinsics;
      depth = io::ReadImageFile(InFrame(args.frame, "depth.png"), cv::IMREAD_UNCHANGED, CV_16UC1,
                                "a 16-bit depth image", cv::Size(K.width, K.height));
      surface = EvaluationMesh(poses.part, poses.mesh_path);
      vsd = io::VsdFrame{&depth, &surface};
    }
  }
  const io::Evaluation e =
      io::Evaluate(poses, truth, model, camera ? &*camera : nullptr, vsd ? &*vsd : nullptr);
  nlohmann::json j = io::EvaluationToJson(e);
  j["frame"] = args.frame;
  j["poses"] = args.poses;
  j["detector"] = poses.detector;
  j["timing_ms"] = poses.timing_ms;
  WriteJsonFile(out, j);
  std::printf("traytwin eval: %s against %s (%s detector)\n%s  wrote %s\n", args.poses.c_str(),
              InFrame(args.frame, "gt.json").c_str(), poses.detector.c_str(),
              io::EvaluationSummary(e).c_str(), out.c_str());
  return kOk;
}

}  // namespace traytwin::apps

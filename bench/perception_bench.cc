// traytwin_perception_bench: how fast and how well perception works on rendered frames of the
// default cell (d415 noise), on one core, against a plain PCL implementation of the same pose
// stages on the same segments.
//
//   traytwin_perception_bench [frames] [repeats] [detector]
//                             (defaults: 3 frames, 5 repeats, the scene's detector; or classical,
//                              oracle, onnx)
//
// Prints, per implementation, the median time per frame (detection included, file loading
// excluded) and per part, and the accuracy against the ground truth.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <opencv2/core/utility.hpp>
#include <string>
#include <vector>

#include "bench/pcl_baseline.h"
#include "io/evaluation.h"
#include "io/poses_io.h"
#include "perception/pipeline.h"
#include "sim/capture.h"
#include "sim/cell.h"
#include "sim/gl_context.h"

using namespace traytwin;
using Clock = std::chrono::steady_clock;

namespace {

double Ms(Clock::time_point since) {
  return std::chrono::duration<double, std::milli>(Clock::now() - since).count();
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

struct Tally {
  std::vector<double> frame_ms, pose_ms;  // per frame: the whole, and the pose stages alone
  int parts = 0, posed = 0;
  std::vector<double> grasp, axis;
  void Add(const io::Evaluation& e) {
    parts += e.present;
    posed += e.posed;
    for (const auto& p : e.parts) {
      if (!p.posed || !p.present) continue;
      grasp.push_back(p.grasp_error);
      axis.push_back(p.axis_error);
    }
  }
};

void Print(const char* name, const Tally& t, double per_frame_parts) {
  std::vector<double> g = t.grasp, a = t.axis;
  std::sort(g.begin(), g.end());
  std::sort(a.begin(), a.end());
  auto q = [](const std::vector<double>& v, double f) {
    return v.empty() ? 0 : v[std::min(v.size() - 1, size_t(f * v.size()))];
  };
  std::printf("%-13s %9.1f %9.2f %10.2f | %3d/%-3d %6.2f %6.2f %6.2f | %6.2f %6.2f %6.2f\n", name,
              Median(t.frame_ms), Median(t.frame_ms) / per_frame_parts,
              Median(t.pose_ms) / per_frame_parts, t.posed, t.parts, q(g, 0.5) * 1e3,
              q(g, 0.95) * 1e3, g.empty() ? 0 : g.back() * 1e3, q(a, 0.5) * 180 / M_PI,
              q(a, 0.95) * 180 / M_PI, a.empty() ? 0 : a.back() * 180 / M_PI);
}

}  // namespace

int main(int argc, char** argv) {
  const int frames = argc > 1 ? std::atoi(argv[1]) : 3;
  const int repeats = argc > 2 ? std::atoi(argv[2]) : 5;
  // the detector: the scene's (classical), or as the third argument classical, oracle or onnx
  const std::string detector_name = argc > 3 ? argv[3] : "";
  const std::string scene_file = std::string(TRAYTWIN_SOURCE_DIR) + "/scenes/default.yaml";
  auto gl = sim::GlContext::Create();
  cv::setNumThreads(1);  // one core, as the targets are stated

  Tally ours, pcl;
  for (int f = 0; f < frames; ++f) {
    sim::Scene scene = sim::LoadScene(scene_file);
    scene.seed = f + 1;
    sim::Cell cell(scene);
    const sim::SettleReport settle = cell.Settle();
    sim::Renderer renderer(cell.model());
    const sim::Capture cap = sim::CaptureFrame(cell, renderer, &settle);
    perception::PartModel part;
    part.shape = {cell.layout().part.radius, cell.layout().part.length};
    const perception::Pipeline pipeline(sim::PerceptionOptionsOf(scene), part,
                                        {scene.gripper.opening, scene.gripper.pad_height},
                                        static_cast<uint64_t>(scene.seed));
    if (detector_name == "classical")
      scene.perception.detector.kind = perception::DetectorKind::kClassical;
    if (detector_name == "oracle")
      scene.perception.detector.kind = perception::DetectorKind::kOracle;
    if (detector_name == "onnx") scene.perception.detector.kind = perception::DetectorKind::kOnnx;
    const auto detector =
        perception::MakeDetector(scene.perception.detector, part.shape, cap.tray, &cap.truth, 1);
    const perception::ModelCloud eval_model =
        perception::SampleCylinder(part.shape.radius, part.shape.length, 2000, 1);

    // traytwin
    perception::FrameResult result;
    for (int r = 0; r < repeats; ++r) {
      result = pipeline.Run(cap.frame, cap.tray, *detector);
      const auto& t = result.timing_ms;
      ours.frame_ms.push_back(t.at("total"));
      ours.pose_ms.push_back(t.at("coarse") + t.at("icp") + t.at("silhouette") + t.at("grasp"));
    }
    if (std::getenv("TRAYTWIN_BENCH_DEBUG")) {
      for (const auto& p : result.parts) {
        if (p.status != perception::PartStatus::kOk) {
          std::fprintf(stderr, "frame %d hole [%d,%d]: %s: %s\n", f + 1, p.hole[0], p.hole[1],
                       perception::StatusName(p.status), p.reason.c_str());
        }
      }
    }
    ours.Add(
        io::Evaluate(io::PosesOf(result, detector->name(), part.shape), cap.truth, eval_model));

    // PCL, on the same detections and segments, for the parts traytwin fitted or tried to
    const bench::PclBaseline baseline(pipeline.model().model);
    const Eigen::Vector3d up = cap.tray.X_WT.linear().col(2);
    const Eigen::Vector3d diagonal = cap.tray.X_WT.linear() * Eigen::Vector3d(1, 1, 0).normalized();
    perception::FrameResult base;
    for (int r = 0; r < repeats; ++r) {
      const auto start = Clock::now();
      base = perception::FrameResult();
      base.detections = detector->Detect(cap.frame, cap.tray);
      const perception::Pipeline::Segmentation seg =
          pipeline.Segment(cap.frame, cap.tray, base.detections);
      base.detection_hole = seg.detection_hole;
      const auto pose_start = Clock::now();
      for (size_t h = 0; h < cap.tray.holes.size(); ++h) {
        perception::PartResult p;
        p.hole = cap.tray.holes[h].hole;
        const perception::PartStatus ours_status = result.parts[h].status;
        p.found = result.parts[h].found;
        p.status = perception::PartStatus::kNotFound;
        if (ours_status != perception::PartStatus::kNotFound &&
            ours_status != perception::PartStatus::kTooFewPoints) {
          const bench::BaselinePose b = baseline.Estimate(
              seg.holes[h].points_W, up, cap.frame.camera.X_WC.translation(), part.shape);
          if (std::getenv("TRAYTWIN_BENCH_DEBUG") && r == 0) {
            const auto& t = cap.truth.parts;
            for (const auto& tp : t) {
              if (tp.hole != p.hole) continue;
              std::fprintf(stderr, "hole [%d,%d] start axis err %.1f deg, final %.1f deg, ok %d\n",
                           p.hole[0], p.hole[1],
                           std::acos(std::min(1.0, b.start.linear().col(2).dot(tp.axis_W))) * 57.3,
                           std::acos(std::min(1.0, b.X_WP.linear().col(2).dot(tp.axis_W))) * 57.3,
                           b.ok);
            }
          }
          if (b.ok) {
            p.status = perception::PartStatus::kOk;
            p.X_WP = b.X_WP;
            p.axis_W = b.X_WP.linear().col(2);
            p.grasp = perception::PlanGrasp(b.X_WP, part.shape,
                                            {scene.gripper.opening, scene.gripper.pad_height}, up,
                                            diagonal, scene.perception.grasp, 0.001);
          } else {
            p.status = perception::PartStatus::kIcpDiverged;
          }
        }
        base.parts.push_back(p);
      }
      pcl.pose_ms.push_back(Ms(pose_start));
      pcl.frame_ms.push_back(Ms(start));
    }
    pcl.Add(io::Evaluate(io::PosesOf(base, "classical", part.shape), cap.truth, eval_model));
  }

  const double parts_per_frame = 64;
  std::printf(
      "perception on %d rendered frames of scenes/default.yaml (d415 depth), one core, median of "
      "%d runs\n",
      frames, repeats);
  std::printf("%-13s %9s %9s %10s | %7s %6s %6s %6s | %6s %6s %6s\n", "", "frame ms", "ms/part",
              "pose/part", "posed", "grasp", "p95", "max", "axis", "p95", "max");
  std::printf("%-13s %9s %9s %10s | %7s %20s | %20s\n", "", "", "", "", "", "(mm to true axis)",
              "(deg)");
  Print("traytwin", ours, parts_per_frame);
  Print("PCL baseline", pcl, parts_per_frame);
  std::printf("PCL / traytwin time: %.2fx per frame, %.2fx for the pose stages alone\n",
              Median(pcl.frame_ms) / Median(ours.frame_ms),
              Median(pcl.pose_ms) / Median(ours.pose_ms));
  std::printf(
      "(the paper: 0.38 s per part, 0.20 s segmentation + 0.18 s pose, on a 3.3 GHz CPU)\n");
  return 0;
}

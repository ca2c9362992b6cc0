// traytwin run: the whole cell on one tray. Settle, capture, perceive, pick every part, and
// write results.json, the frame, and a video of each failed pick.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <numeric>

#include "apps/commands.h"
#include "apps/run_results.h"
#include "common/errors.h"
#include "common/input_checks.h"
#include "common/json_io.h"
#include "common/output_file.h"
#include "common/units.h"
#include "io/frame_io.h"
#include "io/ground_truth_io.h"
#include "io/poses_io.h"
#include "io/tray_prior_io.h"
#include "sim/cell.h"
#include "sim/gl_context.h"
#include "sim/pick_video.h"
#include "sim/scene.h"
#include "sim/tray_run.h"

namespace traytwin::apps {

namespace fs = std::filesystem;

namespace {}  // namespace

int RunCell(const RunArgs& args_in) {
  RunArgs args = args_in;
  if (args.out.empty()) args.out = (fs::path("out") / fs::path(args.scene).stem()).string();
  sim::Scene scene = sim::LoadScene(args.scene);
  ApplySeed(args.seed, &scene);
  ApplyDetector(args.detector, &scene.perception.detector);
  sim::RunOptions options;
  options.scorer = sim::ParseScorer(args.scorer);
  options.record_failures = !args.no_video;
  const sim::GlBackend backend = GlBackendFlag(args.gl);

  sim::Cell cell(scene);
  auto gl = sim::GlContext::Create(backend);
  sim::Renderer renderer(cell.model());
  const sim::RunReport rep = sim::RunTray(cell, renderer, options);

  // the frame, as render writes it, and what perception made of it
  const fs::path out(args.out);
  io::WriteFrame(args.out, rep.capture.frame);
  io::WriteGroundTruth((out / "gt.json").string(), rep.capture.truth);
  io::WriteTrayPrior((out / "tray.json").string(), rep.capture.tray);
  WriteOutputFile((out / "scene.yaml").string(), sim::SaveScene(scene));
  const sim::PartGeometry& geometry = cell.part_geometry();
  io::WritePoses((out / "poses.json").string(), rep.perception, rep.capture.tray, rep.detector,
                 {geometry.dims.radius, geometry.dims.length}, geometry.mesh_path);

  std::map<int, std::string> videos;
  for (const sim::PartRun& p : rep.parts) {
    if (!p.recording) continue;
    const std::string stem =
        (out / "videos" / ("pick_" + std::to_string(p.hole[0]) + "_" + std::to_string(p.hole[1])))
            .string();
    const std::string caption = "[" + std::to_string(p.hole[0]) + ", " + std::to_string(p.hole[1]) +
                                "] " + sim::FailureName(p.failure);
    const sim::PickVideo v = sim::WritePickVideo(cell, *p.recording, p.tool_yaw, stem, caption);
    videos[p.part] = fs::relative(v.path, out).string();
  }
  WriteJsonFile((out / "results.json").string(), RunResultsJson(rep, scene, args.scene, videos));

  // the summary for the person at the terminal
  const int n = static_cast<int>(rep.parts.size());
  std::printf("traytwin run: %s, seed %d, %s scorer\n", args.scene.c_str(), scene.seed,
              sim::ScorerName(rep.scorer));
  std::printf(
      "  %d parts, %d picked: %d succeeded (%.1f %%)%s\n", n, rep.attempted, rep.succeeded,
      n ? 100.0 * rep.succeeded / n : 0.0,
      rep.settle.all_at_rest && rep.settle.all_in_hole ? "" : "; SOME PARTS DID NOT SETTLE");
  std::map<std::string, int> counts;
  for (const sim::PartRun& p : rep.parts)
    ++counts[p.success ? "success" : sim::FailureName(p.failure)];
  std::printf("  %-24s %5s\n", "outcome", "parts");
  for (const auto& [reason, count] : counts) std::printf("  %-24s %5d\n", reason.c_str(), count);
  if (counts.count("jaw_on_neighbour")) {
    std::printf(
        "  of the pads on a neighbour, %d where a closing direction would have kept clear with the "
        "true "
        "poses (the others: the layout leaves none)\n",
        rep.jaw_on_neighbour_with_a_clear_yaw);
  }
  int posed = 0;
  std::vector<double> grasp_err;
  for (const sim::PartRun& p : rep.parts) {
    if (p.posed) grasp_err.push_back(p.grasp_error);
  }
  posed = static_cast<int>(grasp_err.size());
  std::sort(grasp_err.begin(), grasp_err.end());
  std::printf("  perception %.0f ms: %d of %d posed, grasp error median %.2f mm\n",
              rep.perception.timing_ms.at("total"), posed, n,
              grasp_err.empty() ? 0.0 : grasp_err[grasp_err.size() / 2] * 1e3);
  if (rep.perception.localised) {
    const perception::TrayLocalisation& f = rep.perception.tray_found;
    if (f.ok) {
      std::printf("  tray found %.2f mm, %.3f deg from its calibration; the %s's pose kept\n",
                  f.correction_translation.norm() * 1e3, f.correction_angle * 180 / M_PI,
                  rep.perception.reference == perception::TrayReference::kTray ? "tray" : "camera");
    } else {
      std::printf("  the tray was not found in the frame: %s\n", f.reason.c_str());
    }
  }
  std::vector<double> cycle;
  for (const sim::PartRun& p : rep.parts) {
    if (p.attempted) cycle.push_back(p.cycle_time);
  }
  std::sort(cycle.begin(), cycle.end());
  if (!cycle.empty()) {
    std::printf("  motion %.1f s planned; cycle time a pick: median %.2f s, max %.2f s\n",
                rep.motion_time, cycle[cycle.size() / 2], cycle.back());
  }
  std::printf(
      "  wall %.2f s: settle %.2f, capture %.2f, perception %.2f, picks %.2f (%.1f ms a pick)\n",
      rep.total_wall, rep.settle_wall, rep.capture_wall, rep.perception_wall, rep.picks_wall,
      rep.attempted > 0 ? 1e3 * rep.picks_wall / rep.attempted : 0.0);
  if (rep.reperceptions > 0) {
    std::printf("  perceived again (%s): %d frames, %.2f s of the picks' wall (%.1f ms a frame)\n",
                control::ReperceiveName(rep.reperceive), rep.reperceptions, rep.reperceive_wall,
                1e3 * rep.reperceive_wall / rep.reperceptions);
  }
  for (const sim::PartRun& p : rep.parts) {
    if (p.success) continue;
    const auto v = videos.find(p.part);
    std::printf("    [%d, %d] tilt %.1f deg: %s: %s%s\n", p.hole[0], p.hole[1], p.tilt * kDegPerRad,
                sim::FailureName(p.failure), p.detail.c_str(),
                v == videos.end() ? "" : (" (" + v->second + ")").c_str());
  }
  for (const sim::PhantomPick& p : rep.phantoms) {
    std::printf("    [%d, %d]: perception gave a grasp for an empty hole\n", p.hole[0], p.hole[1]);
  }
  std::printf(
      "  wrote %s/: results.json poses.json rgb.png depth.png mask.png camera.json gt.json "
      "tray.json scene.yaml%s\n",
      args.out.c_str(), videos.empty() ? "" : " videos/");
  return kOk;
}

}  // namespace traytwin::apps

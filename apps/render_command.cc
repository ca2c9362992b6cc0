// traytwin render: build, settle and photograph one tray; write the frame directory.

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "apps/commands.h"
#include "common/errors.h"
#include "common/input_checks.h"
#include "common/json_io.h"
#include "common/output_file.h"
#include "io/frame_io.h"
#include "io/ground_truth_io.h"
#include "io/tray_prior_io.h"
#include "perception/frame.h"
#include "sim/capture.h"
#include "sim/cell.h"
#include "sim/gl_context.h"
#include "sim/scene.h"

namespace traytwin::apps {

namespace fs = std::filesystem;

namespace {

double Ms(double seconds) { return seconds * 1e3; }

double PeakRssMb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss / 1024.0;
}

}  // namespace

int Render(const RenderArgs& args) {
  // everything that can be wrong with the input is checked before anything is written
  sim::Scene scene = LoadSceneWithSetFlags(args.scene, args.overrides);
  ApplySeed(args.seed, &scene);
  if (args.depth_model) {
    const std::optional<sim::DepthModel> model = sim::DepthModelNamed(*args.depth_model);
    if (!model) {
      throw InputError("", 0, "--depth-model",
                       "'" + Excerpt(*args.depth_model) + "' is not one of: ideal, d415, stereo");
    }
    scene.camera.depth_model = *model;
  }
  const sim::GlBackend backend = GlBackendFlag(args.gl);

  sim::Cell cell(scene);
  const sim::SettleReport settle = cell.Settle();
  auto gl = sim::GlContext::Create(backend);
  sim::Renderer renderer(cell.model());
  const sim::Capture cap = sim::CaptureFrame(cell, renderer, &settle);

  io::WriteFrame(args.out, cap.frame);
  io::WriteGroundTruth((fs::path(args.out) / "gt.json").string(), cap.truth);
  io::WriteTrayPrior((fs::path(args.out) / "tray.json").string(), cap.tray);
  WriteOutputFile((fs::path(args.out) / "scene.yaml").string(), sim::SaveScene(scene));
  const bool stereo = scene.camera.depth_model == sim::DepthModel::kStereo;
  if (stereo) {
    // the IR pair as the imagers read it, 10 bits in 16-bit PNGs
    io::WriteImageFile((fs::path(args.out) / "ir_left.png").string(), cap.stereo.left_ir);
    io::WriteImageFile((fs::path(args.out) / "ir_right.png").string(), cap.stereo.right_ir);
  }

  nlohmann::json info;
  info["renderer"] = {{"backend", sim::GlBackendName(gl->backend())},
                      {"context", gl->description()},
                      {"gl_renderer", gl->Renderer()}};
  info["timing_ms"] = {{"rgb", Ms(cap.timing.rgb)},
                       {"depth_mask", Ms(cap.timing.depth_mask)},
                       {"sensor", Ms(cap.timing.sensor)},
                       {"ground_truth", Ms(cap.timing.truth)},
                       {"settle_wall", Ms(settle.wall_time)}};
  if (stereo) {
    info["stereo_ms"] = {
        {"render", Ms(cap.stereo.render_s)},
        {"image_formation", Ms(cap.stereo.form_s)},
        {"matching", Ms(cap.stereo.match_s)},
        {"registration", Ms(cap.stereo.register_s)},
        {"disparities",
         {cap.stereo.min_disparity, cap.stereo.min_disparity + cap.stereo.num_disparities}}};
  }
  info["peak_rss_mb"] = PeakRssMb();
  info["settle"] = {{"sim_time_s", settle.sim_time},
                    {"steps", settle.steps},
                    {"all_at_rest", settle.all_at_rest},
                    {"all_in_hole", settle.all_in_hole},
                    {"warnings", settle.warnings}};
  WriteJsonFile((fs::path(args.out) / "render_info.json").string(), info);

  // summary for the person at the terminal
  int tilted = 0;
  double req_lo = 1e9, req_hi = -1e9, got_lo = 1e9, got_hi = -1e9, upright_max = 0;
  for (size_t k = 0; k < cap.truth.parts.size(); ++k) {
    const auto& t = cap.truth.parts[k];
    if (cell.layout().parts[k].tilted) {
      ++tilted;
      req_lo = std::min(req_lo, t.requested_tilt_deg);
      req_hi = std::max(req_hi, t.requested_tilt_deg);
      got_lo = std::min(got_lo, t.tilt_deg);
      got_hi = std::max(got_hi, t.tilt_deg);
    } else {
      upright_max = std::max(upright_max, t.tilt_deg);
    }
  }
  std::printf("traytwin render: %s, seed %d\n", args.scene.c_str(), scene.seed);
  std::printf("  %zu parts in %d holes; %d tilted", cap.truth.parts.size(),
              scene.tray.rows * scene.tray.cols, tilted);
  if (tilted)
    std::printf(" (drawn %.1f-%.1f deg, settled %.1f-%.1f deg)", req_lo, req_hi, got_lo, got_hi);
  std::printf(", upright within %.2f deg\n", upright_max);
  std::printf("  settled in %.2f s simulated (%.2f s wall): %s\n", settle.sim_time,
              settle.wall_time,
              settle.all_at_rest && settle.all_in_hole ? "all parts at rest in their holes"
                                                       : "SOME PARTS DID NOT SETTLE");
  for (size_t k = 0; k < settle.parts.size(); ++k) {
    if (!settle.parts[k].problem.empty()) {
      std::printf("    part at [%d, %d]: %s\n", cell.layout().parts[k].row,
                  cell.layout().parts[k].col, settle.parts[k].problem.c_str());
    }
  }
  for (const std::string& w : settle.warnings) std::printf("    MuJoCo: %s\n", w.c_str());
  std::printf("  %dx%d frame via %s (%s): rgb %.0f ms, depth+mask %.0f ms, %s sensor %.0f ms\n",
              cap.frame.rgb.cols, cap.frame.rgb.rows, gl->description().c_str(),
              gl->Renderer().c_str(), Ms(cap.timing.rgb), Ms(cap.timing.depth_mask),
              sim::DepthModelName(scene.camera.depth_model), Ms(cap.timing.sensor));
  std::printf("  peak memory %.0f MB\n", PeakRssMb());
  if (stereo) {
    std::printf(
        "  stereo: renders %.0f ms, IR images %.0f ms, matching %.0f ms over disparities [%d, %d), "
        "registration %.0f ms\n",
        Ms(cap.stereo.render_s), Ms(cap.stereo.form_s), Ms(cap.stereo.match_s),
        cap.stereo.min_disparity, cap.stereo.min_disparity + cap.stereo.num_disparities,
        Ms(cap.stereo.register_s));
  }
  std::printf(
      "  wrote %s/: rgb.png depth.png mask.png camera.json gt.json tray.json scene.yaml "
      "render_info.json%s\n",
      args.out.c_str(), stereo ? " ir_left.png ir_right.png" : "");
  const bool settled = settle.all_at_rest && settle.all_in_hole;
  return settled || !args.strict ? kOk : kNotSettled;
}

}  // namespace traytwin::apps

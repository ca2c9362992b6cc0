// traytwin run: the whole cell on one tray. Settle, capture, perceive, pick every part, and
// write results.json, the frame, and a video of each failed pick.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <numeric>

#include <nlohmann/json.hpp>

#include "apps/commands.h"
#include "common/errors.h"
#include "perception/json_io.h"
#include "perception/poses_io.h"
#include "sim/cell.h"
#include "sim/gl_context.h"
#include "sim/pick_video.h"
#include "sim/scene.h"
#include "sim/tray_run.h"

namespace traytwin::apps {

namespace fs = std::filesystem;

namespace {

constexpr double kDeg = 180.0 / 3.14159265358979323846;

nlohmann::json Hole(const std::array<int, 2>& h) { return nlohmann::json::array({h[0], h[1]}); }

// Median, 95th percentile and maximum.
nlohmann::json Spread(std::vector<double> v, double scale) {
  if (v.empty()) return nullptr;
  std::sort(v.begin(), v.end());
  auto At = [&](double q) { return v[static_cast<size_t>(std::lround(q * (v.size() - 1)))] * scale; };
  return {{"median", At(0.5)}, {"p95", At(0.95)}, {"max", v.back() * scale}};
}

nlohmann::json RunResultsJson(const sim::RunReport& rep, const sim::Scene& scene,
                              const std::string& scene_file,
                              const std::map<int, std::string>& videos) {
  nlohmann::json parts = nlohmann::json::array();
  std::map<std::string, int> failures;
  for (int f = 1; f < sim::kNumPickFailures; ++f) failures[sim::FailureName(static_cast<sim::PickFailure>(f))] = 0;
  std::vector<double> cycle, grasp_err, axis_err;
  for (const sim::PartRun& p : rep.parts) {
    if (!p.success) ++failures[sim::FailureName(p.failure)];
    if (p.attempted) cycle.push_back(p.cycle_time);
    if (p.posed) {
      grasp_err.push_back(p.grasp_error);
      axis_err.push_back(p.axis_error);
    }
    nlohmann::json knocked = nlohmann::json::array();
    for (int k : p.outcome.knocked_out) knocked.push_back(Hole(rep.parts[k].hole));
    const auto video = videos.find(p.part);
    parts.push_back({
        {"hole", Hole(p.hole)},
        {"tilt_deg", p.tilt * kDeg},
        {"order", p.order < 0 ? nlohmann::json(nullptr) : nlohmann::json(p.order)},
        {"perception", {{"status", p.perception_status},
                        {"reason", p.perception_reason},
                        {"grasp_error_mm", p.posed ? nlohmann::json(p.grasp_error * 1e3) : nlohmann::json(nullptr)},
                        {"axis_error_deg", p.posed ? nlohmann::json(p.axis_error * kDeg) : nlohmann::json(nullptr)}}},
        {"attempted", p.attempted},
        {"success", p.success},
        {"reason", p.success ? "none" : sim::FailureName(p.failure)},
        {"detail", p.detail},
        {"cycle_time_s", p.attempted ? nlohmann::json(p.cycle_time) : nlohmann::json(nullptr)},
        {"grasp_raised_mm", p.grasp_raised * 1e3},
        {"lift_mm", p.outcome.lift * 1e3},
        {"slip_mm", p.outcome.slip * 1e3},
        {"grip_width_mm", p.outcome.grip_width * 1e3},
        {"landing_force_n", p.outcome.landing_force},
        {"live_parts", p.outcome.live_parts},
        {"knocked_out", knocked},
        {"video", video == videos.end() ? nlohmann::json(nullptr) : nlohmann::json(video->second)},
    });
  }
  nlohmann::json phantoms = nlohmann::json::array();
  for (const sim::PhantomPick& p : rep.phantoms) phantoms.push_back({{"hole", Hole(p.hole)}, {"cycle_time_s", p.cycle_time}});
  const int n = static_cast<int>(rep.parts.size());
  nlohmann::json summary = {
      {"parts", n},
      {"attempted", rep.attempted},
      {"succeeded", rep.succeeded},
      {"success_rate", n ? static_cast<double>(rep.succeeded) / n : 0.0},
      {"failures", failures},
      {"phantom_picks", rep.phantoms.size()},
      {"perception_time_s", rep.perception.timing_ms.at("total") * 1e-3},
      {"motion_time_s", rep.motion_time},
      {"cycle_time_s", Spread(cycle, 1.0)},
      {"cycle_time_mean_s", cycle.empty() ? nlohmann::json(nullptr)
                                          : nlohmann::json(std::accumulate(cycle.begin(), cycle.end(), 0.0) / cycle.size())},
      {"perception", {{"posed", grasp_err.size()},
                      {"grasp_error_mm", Spread(grasp_err, 1e3)},
                      {"axis_error_deg", Spread(axis_err, kDeg)}}},
      {"pick_sim_time_s", rep.pick_sim_time},
      {"wall_time_s", {{"settle", rep.settle_wall},
                       {"capture", rep.capture_wall},
                       {"perception", rep.perception_wall},
                       {"picks", rep.picks_wall},
                       {"total", rep.total_wall}}},
      {"settled", rep.settle.all_at_rest && rep.settle.all_in_hole},
  };
  return {{"scene", scene_file}, {"seed", scene.seed}, {"scorer", sim::ScorerName(rep.scorer)},
          {"summary", summary}, {"parts", parts}, {"phantoms", phantoms}};
}

}  // namespace

int RunCell(const RunArgs& args_in) {
  RunArgs args = args_in;
  if (args.out.empty()) args.out = (fs::path("out") / fs::path(args.scene).stem()).string();
  sim::Scene scene = sim::LoadScene(args.scene);
  ApplySeed(args.seed, &scene);
  sim::RunOptions options;
  if (args.scorer == "physics") options.scorer = sim::Scorer::kPhysics;
  else if (args.scorer == "geometric") options.scorer = sim::Scorer::kGeometric;
  else throw InputError("", 0, "--scorer", "'" + args.scorer + "' is not one of: physics, geometric");
  options.record_failures = !args.no_video;
  const sim::GlBackend backend = sim::ParseGlBackend(args.gl);

  sim::Cell cell(scene);
  auto gl = sim::GlContext::Create(backend);
  sim::Renderer renderer(cell.model());
  const sim::RunReport rep = sim::RunTray(cell, renderer, options);

  // the frame, as render writes it, and what perception made of it
  const fs::path out(args.out);
  perception::WriteFrame(args.out, rep.capture.frame);
  perception::WriteGroundTruth((out / "gt.json").string(), rep.capture.truth);
  perception::WriteTrayPrior((out / "tray.json").string(), rep.capture.tray);
  perception::WriteFileAtomically((out / "scene.yaml").string(), sim::SaveScene(scene));
  const sim::PartGeometry& geometry = cell.part_geometry();
  perception::WritePoses((out / "poses.json").string(), rep.perception, rep.capture.tray,
                         rep.detector,
                         {geometry.dims.radius, geometry.dims.length}, geometry.mesh_path);

  std::map<int, std::string> videos;
  for (const sim::PartRun& p : rep.parts) {
    if (!p.recording) continue;
    const std::string stem = (out / "videos" / ("pick_" + std::to_string(p.hole[0]) + "_" + std::to_string(p.hole[1]))).string();
    const std::string caption = "[" + std::to_string(p.hole[0]) + ", " + std::to_string(p.hole[1]) + "] " +
                                sim::FailureName(p.failure);
    const sim::PickVideo v = sim::WritePickVideo(cell, *p.recording, p.tool_yaw, stem, caption);
    videos[p.part] = fs::relative(v.path, out).string();
  }
  perception::WriteJsonFile((out / "results.json").string(), RunResultsJson(rep, scene, args.scene, videos));

  // the summary for the person at the terminal
  const int n = static_cast<int>(rep.parts.size());
  std::printf("traytwin run: %s, seed %d, %s scorer\n", args.scene.c_str(), scene.seed, sim::ScorerName(rep.scorer));
  std::printf("  %d parts, %d picked: %d succeeded (%.1f %%)%s\n", n, rep.attempted, rep.succeeded,
              n ? 100.0 * rep.succeeded / n : 0.0,
              rep.settle.all_at_rest && rep.settle.all_in_hole ? "" : "; SOME PARTS DID NOT SETTLE");
  std::map<std::string, int> counts;
  for (const sim::PartRun& p : rep.parts) ++counts[p.success ? "success" : sim::FailureName(p.failure)];
  std::printf("  %-24s %5s\n", "outcome", "parts");
  for (const auto& [reason, count] : counts) std::printf("  %-24s %5d\n", reason.c_str(), count);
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
  std::vector<double> cycle;
  for (const sim::PartRun& p : rep.parts) {
    if (p.attempted) cycle.push_back(p.cycle_time);
  }
  std::sort(cycle.begin(), cycle.end());
  if (!cycle.empty()) {
    std::printf("  motion %.1f s planned; cycle time a pick: median %.2f s, max %.2f s\n", rep.motion_time,
                cycle[cycle.size() / 2], cycle.back());
  }
  std::printf("  wall %.2f s: settle %.2f, capture %.2f, perception %.2f, picks %.2f (%.1f ms a pick)\n",
              rep.total_wall, rep.settle_wall, rep.capture_wall, rep.perception_wall, rep.picks_wall,
              rep.attempted > 0 ? 1e3 * rep.picks_wall / rep.attempted : 0.0);
  for (const sim::PartRun& p : rep.parts) {
    if (p.success) continue;
    const auto v = videos.find(p.part);
    std::printf("    [%d, %d] tilt %.1f deg: %s: %s%s\n", p.hole[0], p.hole[1], p.tilt * kDeg,
                sim::FailureName(p.failure), p.detail.c_str(),
                v == videos.end() ? "" : (" (" + v->second + ")").c_str());
  }
  for (const sim::PhantomPick& p : rep.phantoms) {
    std::printf("    [%d, %d]: perception gave a grasp for an empty hole\n", p.hole[0], p.hole[1]);
  }
  std::printf("  wrote %s/: results.json poses.json rgb.png depth.png mask.png camera.json gt.json tray.json scene.yaml%s\n",
              args.out.c_str(), videos.empty() ? "" : " videos/");
  return kOk;
}

}  // namespace traytwin::apps

#include "apps/run_results.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "common/units.h"

namespace traytwin::apps {
namespace {

nlohmann::json OrNull(bool present, double value) {
  return present ? nlohmann::json(value) : nlohmann::json(nullptr);
}

}  // namespace

nlohmann::json HoleJson(const std::array<int, 2>& h) { return nlohmann::json::array({h[0], h[1]}); }

nlohmann::json SpreadJson(std::vector<double> v, double scale) {
  if (v.empty()) return nullptr;
  std::sort(v.begin(), v.end());
  auto At = [&](double q) {
    return v[static_cast<size_t>(std::lround(q * (v.size() - 1)))] * scale;
  };
  return {{"median", At(0.5)}, {"p95", At(0.95)}, {"max", v.back() * scale}};
}

nlohmann::json SummaryJson(const sim::RunReport& rep) {
  std::map<std::string, int> failures;
  for (int f = 1; f < sim::kNumPickFailures; ++f)
    failures[sim::FailureName(static_cast<sim::PickFailure>(f))] = 0;
  std::vector<double> cycle, grasp_err, axis_err;
  for (const sim::PartRun& p : rep.parts) {
    if (!p.success) ++failures[sim::FailureName(p.failure)];
    if (p.attempted) cycle.push_back(p.cycle_time);
    if (p.posed) {
      grasp_err.push_back(p.grasp_error);
      axis_err.push_back(p.axis_error);
    }
  }
  const int n = static_cast<int>(rep.parts.size());
  return {
      {"parts", n},
      {"attempted", rep.attempted},
      {"succeeded", rep.succeeded},
      {"success_rate", n ? static_cast<double>(rep.succeeded) / n : 0.0},
      {"failures", failures},
      {"phantom_picks", rep.phantoms.size()},
      {"jaw_on_neighbour_with_a_clear_yaw", rep.jaw_on_neighbour_with_a_clear_yaw},
      {"motion_time_s", rep.motion_time},
      {"cycle_time_s", SpreadJson(cycle, 1.0)},
      {"cycle_time_mean_s",
       OrNull(!cycle.empty(), std::accumulate(cycle.begin(), cycle.end(), 0.0) /
                                  std::max<size_t>(1, cycle.size()))},
      {"perception",
       {{"posed", grasp_err.size()},
        {"empty_holes_reported", rep.evaluation.false_found},
        {"grasp_error_mm", SpreadJson(grasp_err, 1e3)},
        {"axis_error_deg", SpreadJson(axis_err, kDegPerRad)},
        {"cell", CellFacts(rep)}}},
      {"settled", rep.settle.all_at_rest && rep.settle.all_in_hole},
  };
}

nlohmann::json CellFacts(const sim::RunReport& rep) {
  // the cell as perception saw it at the tray's centre: what the sensor gives a part there
  const perception::FrameResult& result = rep.perception;
  const nlohmann::json t = io::ThresholdsToJson(result.thresholds);
  nlohmann::json facts;
  for (const char* key : {"depth_mm", "sigma_z_mm", "footprint_mm", "expected_points",
                          "surface_clearance_mm", "max_correspondence_mm", "min_points"}) {
    facts[key] = t.at(key);
  }
  // how far the frame moved the calibration, and how far the world perception placed the tray
  // in is from the true one: what every grasp carries
  if (result.localised && result.tray_found.ok) {
    facts["tray_correction_mm"] = result.tray_found.correction_translation.norm() * 1e3;
    facts["tray_correction_deg"] = result.tray_found.correction_angle * kDegPerRad;
  }
  const perception::GroundTruth& truth = rep.capture.truth;
  if (truth.has_poses) {
    const Eigen::Isometry3d off = truth.X_WT.inverse() * result.X_WT;
    facts["world_error_mm"] = off.translation().norm() * 1e3;
    facts["world_error_deg"] = Eigen::AngleAxisd(off.linear()).angle() * kDegPerRad;
  }
  return facts;
}

nlohmann::json TimingJson(const sim::RunReport& rep) {
  const auto total = rep.perception.timing_ms.find("total");
  return {
      {"perception_time_s", total == rep.perception.timing_ms.end() ? 0.0 : total->second * 1e-3},
      {"pick_sim_time_s", rep.pick_sim_time},
      {"reperceive", control::ReperceiveName(rep.reperceive)},
      {"pick_order", control::PickOrderName(rep.order)},
      {"reperceptions", rep.reperceptions},
      {"wall_time_s",
       {{"settle", rep.settle_wall},
        {"capture", rep.capture_wall},
        {"perception", rep.perception_wall},
        {"picks", rep.picks_wall},
        {"reperceive", rep.reperceive_wall},
        {"total", rep.total_wall}}}};
}

nlohmann::json PartsJson(const sim::RunReport& rep, bool compact,
                         const std::map<int, std::string>& videos) {
  nlohmann::json parts = nlohmann::json::array();
  for (const sim::PartRun& p : rep.parts) {
    nlohmann::json j = {
        {"hole", HoleJson(p.hole)},
        {"tilt_deg", p.tilt * kDegPerRad},
        {"success", p.success},
        {"reason", p.success ? "none" : sim::FailureName(p.failure)},
        {"cycle_time_s", OrNull(p.attempted, p.cycle_time)},
    };
    const nlohmann::json grasp_error = OrNull(p.posed, p.grasp_error * 1e3);
    const nlohmann::json axis_error = OrNull(p.posed, p.axis_error * kDegPerRad);
    if (compact) {
      j["perception_status"] = p.perception_status;
      if (!p.perception_reason.empty()) j["perception_reason"] = p.perception_reason;
      j["points"] = p.points;
      j["grasp_error_mm"] = grasp_error;
      j["axis_error_deg"] = axis_error;
      if (!p.success) j["detail"] = p.detail;
      parts.push_back(j);
      continue;
    }
    nlohmann::json knocked = nlohmann::json::array();
    for (int k : p.outcome.knocked_out) knocked.push_back(HoleJson(rep.parts[k].hole));
    const auto video = videos.find(p.part);
    j["order"] = p.order < 0 ? nlohmann::json(nullptr) : nlohmann::json(p.order);
    j["perception"] = {{"status", p.perception_status},
                       {"reason", p.perception_reason},
                       {"points", p.points},
                       {"grasp_error_mm", grasp_error},
                       {"axis_error_deg", axis_error}};
    j["attempted"] = p.attempted;
    j["detail"] = p.detail;
    j["grasp_raised_mm"] = p.grasp_raised * 1e3;
    j["grasp_depth_below_top_mm"] = OrNull(p.posed, p.grasp_depth_below_top * 1e3);
    j["lift_mm"] = p.outcome.lift * 1e3;
    j["slip_mm"] = p.outcome.slip * 1e3;
    j["grip_width_mm"] = p.outcome.grip_width * 1e3;
    j["landing_force_n"] = p.outcome.landing_force;
    j["live_parts"] = p.outcome.live_parts;
    j["knocked_out"] = knocked;
    j["video"] = video == videos.end() ? nlohmann::json(nullptr) : nlohmann::json(video->second);
    parts.push_back(j);
  }
  return parts;
}

nlohmann::json RunResultsJson(const sim::RunReport& rep, const sim::Scene& scene,
                              const std::string& scene_file,
                              const std::map<int, std::string>& videos) {
  nlohmann::json summary = SummaryJson(rep);
  summary.update(TimingJson(rep));
  nlohmann::json phantoms = nlohmann::json::array();
  for (const sim::PhantomPick& p : rep.phantoms) {
    phantoms.push_back({{"hole", HoleJson(p.hole)}, {"cycle_time_s", p.cycle_time}});
  }
  return {{"scene", scene_file},
          {"seed", scene.seed},
          {"scorer", sim::ScorerName(rep.scorer)},
          {"summary", summary},
          {"parts", PartsJson(rep, false, videos)},
          {"phantoms", phantoms}};
}

}  // namespace traytwin::apps

#include "io/poses_io.h"

#include <cmath>
#include <limits>

#include "common/errors.h"
#include "common/input_checks.h"
#include "common/json_io.h"
#include "common/json_reader.h"
#include "common/units.h"

namespace traytwin::io {

using perception::Detection;
using perception::FrameResult;
using perception::HoleThresholds;
using perception::kMaxImageSide;
using perception::kMaxTraySide;
using perception::PartResult;
using perception::PartStatus;
using perception::PosedBy;
using perception::PosedByName;
using perception::StatusName;
using perception::TrayLocalisation;
using perception::TrayPrior;
using perception::TrayReference;

nlohmann::json ThresholdsToJson(const HoleThresholds& t) {
  return {{"depth_mm", t.depth * 1e3},
          {"sigma_z_mm", t.sigma_z * 1e3},
          {"sigma_lateral_mm", t.sigma_lateral * 1e3},
          {"footprint_mm", t.footprint * 1e3},
          {"expected_points", t.expected_points},
          {"surface_clearance_mm", t.surface_clearance * 1e3},
          {"grow_distance_mm", t.grow_distance * 1e3},
          {"line_inlier_mm", t.line_inlier * 1e3},
          {"plane_inlier_mm", t.plane_inlier * 1e3},
          {"max_correspondence_mm", t.max_correspondence * 1e3},
          {"mse_change_mm2", t.mse_change * 1e6},
          {"transformation_epsilon", t.transformation_epsilon},
          {"max_rmse_mm", t.max_rmse * 1e3},
          {"max_bottom_offset_mm", t.max_bottom_offset * 1e3},
          {"min_found_points", t.min_found_points},
          {"min_points", t.min_points}};
}

nlohmann::json ThresholdsDifferingFrom(const HoleThresholds& t, const HoleThresholds& frame) {
  const nlohmann::json a = ThresholdsToJson(t), b = ThresholdsToJson(frame);
  nlohmann::json out = nlohmann::json::object();
  for (auto it = a.begin(); it != a.end(); ++it) {
    const double x = it.value().get<double>(), y = b.at(it.key()).get<double>();
    if (std::fabs(x - y) > 0.01 * std::max(std::fabs(x), std::fabs(y))) out[it.key()] = it.value();
  }
  return out;
}

namespace {

PartStatus StatusFromName(const std::string& name, const JsonReader& part) {
  constexpr PartStatus kAll[] = {PartStatus::kOk,           PartStatus::kNotFound,
                                 PartStatus::kTooFewPoints, PartStatus::kRansacFailed,
                                 PartStatus::kIcpDiverged,  PartStatus::kFitTooPoor,
                                 PartStatus::kDoesNotFit,   PartStatus::kOutOfReach,
                                 PartStatus::kTrayNotFound, PartStatus::kNoClearGrasp};
  std::string known;
  for (PartStatus s : kAll) {
    if (name == StatusName(s)) return s;
    known += (known.empty() ? "" : ", ") + std::string(StatusName(s));
  }
  part.Fail("status", "unknown status '" + Excerpt(name) + "'; known: " + known);
}

// The tray as the frame showed it, and the poses perception used.
nlohmann::json TrayJson(const FrameResult& result) {
  nlohmann::json t;
  t["localised"] = result.localised;
  t["reference"] = result.reference == TrayReference::kTray ? "tray" : "camera";
  t["X_WC"] = PoseToJson(result.X_WC);
  t["X_WT"] = PoseToJson(result.X_WT);
  if (!result.localised) return t;
  const TrayLocalisation& f = result.tray_found;
  t["found"] = f.ok;
  t["reason"] = f.reason;
  // what the frame shows is the tray relative to the camera
  t["X_CT"] = f.ok ? PoseToJson(result.X_WC.inverse() * result.X_WT) : nlohmann::json();
  t["correction_mm"] = f.correction_translation.norm() * 1e3;
  t["correction_deg"] = f.correction_angle * kDegPerRad;
  t["position_sigma_mm"] = f.position_sigma * 1e3;
  t["rotation_sigma_deg"] = f.rotation_sigma * kDegPerRad;
  t["plane_points"] = f.plane_points;
  t["plane_rms_mm"] = f.plane_rms * 1e3;
  t["rim_points"] = f.rim_points;
  t["outline_points"] = f.outline_points;
  t["edge_rms_px"] = f.edge_rms_px;
  return t;
}

// One part's entry of poses.json.
nlohmann::json PartJson(const PartResult& r, const FrameResult& result, const TrayPrior& tray) {
  nlohmann::json p;
  p["hole"] = {r.hole[0], r.hole[1]};
  p["found"] = r.found;
  p["detected"] = r.detected;
  p["status"] = StatusName(r.status);
  p["reason"] = r.reason;
  p["points"] = r.points;
  const bool posed = r.status == PartStatus::kOk || r.status == PartStatus::kDoesNotFit ||
                     r.status == PartStatus::kOutOfReach || r.status == PartStatus::kNoClearGrasp;
  const bool ok = r.status == PartStatus::kOk;
  p["grasp_W"] = ok ? VectorToJson(r.grasp.p_W) : nlohmann::json();
  p["closing_W"] = ok ? VectorToJson(r.grasp.closing_W) : nlohmann::json();
  p["yaw_rad"] = ok ? nlohmann::json(r.grasp.yaw) : nlohmann::json();
  // a pose that only failed at the grasp is still a measured pose
  p["axis_W"] = posed ? VectorToJson(r.axis_W) : nlohmann::json();
  p["X_WP"] = posed ? PoseToJson(r.X_WP) : nlohmann::json();
  p["tilt_deg"] = posed ? nlohmann::json(r.tilt * kDegPerRad) : nlohmann::json();
  p["grasp_width_mm"] = posed ? nlohmann::json(r.grasp.width * 1e3) : nlohmann::json();
  p["grasp_depth_below_top_mm"] =
      posed ? nlohmann::json(r.grasp.depth_below_top * 1e3) : nlohmann::json();
  const bool fitted =
      posed || r.status == PartStatus::kFitTooPoor || r.status == PartStatus::kIcpDiverged;
  const bool by_depth = fitted && r.posed_by != PosedBy::kOutline;
  p["posed_by"] = posed ? nlohmann::json(PosedByName(r.posed_by)) : nlohmann::json();
  p["outline_rms_px"] =
      posed && r.posed_by != PosedBy::kDepth ? nlohmann::json(r.outline_rms_px) : nlohmann::json();
  p["rmse_mm"] =
      by_depth && std::isfinite(r.rmse) ? nlohmann::json(r.rmse * 1e3) : nlohmann::json();
  p["inlier_fraction"] = by_depth ? nlohmann::json(r.inlier_fraction) : nlohmann::json();
  p["icp_iterations"] = r.icp_iterations;
  p["icp_stop"] = r.icp_stop;
  p["ray_shift_mm"] = by_depth ? nlohmann::json(r.ray_shift * 1e3) : nlohmann::json();
  // how far the pose may be off: one standard deviation of the grasp point along the jaws'
  // closing direction, across it and vertically, and of the axis direction
  if (posed) {
    const Eigen::Vector3d up = tray.X_WT.linear().col(2);
    const Eigen::Vector3d c = r.grasp.closing_W;
    p["grasp_sigma_mm"] = {r.uncertainty.SigmaAlong(c) * 1e3,
                           r.uncertainty.SigmaAlong(up.cross(c).normalized()) * 1e3,
                           r.uncertainty.SigmaAlong(up) * 1e3};
    p["axis_sigma_deg"] = r.uncertainty.axis_sigma * kDegPerRad;
    p["grasp_clearance_mm"] = r.grasp_clearance * 1e3;
    // the chosen grasp's pads from the nearest neighbour, and what it needed
    const bool near = std::isfinite(r.neighbour_clearance);
    p["neighbour_clearance_mm"] =
        near ? nlohmann::json(r.neighbour_clearance * 1e3) : nlohmann::json();
    p["neighbour_clearance_needed_mm"] =
        near ? nlohmann::json(r.neighbour_clearance_needed * 1e3) : nlohmann::json();
    p["grasp_candidates"] = r.grasp_candidates;
    p["clear_grasps"] = r.clear_grasps;
  } else {
    p["grasp_sigma_mm"] = p["axis_sigma_deg"] = p["grasp_clearance_mm"] = nullptr;
    p["neighbour_clearance_mm"] = p["neighbour_clearance_needed_mm"] = nullptr;
    p["grasp_candidates"] = p["clear_grasps"] = 0;
  }
  p["thresholds"] = ThresholdsDifferingFrom(r.thresholds, result.thresholds);
  return p;
}

}  // namespace

nlohmann::json PosesJson(const FrameResult& result, const TrayPrior& tray,
                         const std::string& detector, const PartDims& part,
                         const std::string& mesh_path) {
  nlohmann::json j;
  j["detector"] = detector;
  j["model"] = {{"radius", part.radius}, {"length", part.length}, {"mesh", mesh_path}};
  nlohmann::json parts = nlohmann::json::array();
  for (const PartResult& r : result.parts) parts.push_back(PartJson(r, result, tray));
  j["parts"] = parts;
  nlohmann::json detections = nlohmann::json::array();
  for (size_t i = 0; i < result.detections.size(); ++i) {
    const Detection& d = result.detections[i];
    const int h = result.detection_hole[i];
    detections.push_back(
        {{"box", {d.box.x, d.box.y, d.box.x + d.box.width - 1, d.box.y + d.box.height - 1}},
         {"score", d.score},
         {"hole", h >= 0 ? nlohmann::json({tray.holes[h].hole[0], tray.holes[h].hole[1]})
                         : nlohmann::json()}});
  }
  j["detections"] = detections;
  j["sensor"] = {{"baseline_mm", result.sensor.baseline * 1e3},
                 {"subpixel_px", result.sensor.subpixel_px},
                 {"lateral_px", result.sensor.lateral_px},
                 {"correlation_px", result.sensor.correlation_px},
                 {"window_px", result.sensor.window_px},
                 {"depth_unit_mm", result.sensor.depth_unit * 1e3}};
  j["thresholds"] = ThresholdsToJson(result.thresholds);
  j["tray"] = TrayJson(result);
  j["timing_ms"] = result.timing_ms;
  j["units"] = "metres and radians unless the key says otherwise";
  return j;
}

void WritePoses(const std::string& path, const FrameResult& result, const TrayPrior& tray,
                const std::string& detector, const PartDims& part, const std::string& mesh_path) {
  WriteJsonFile(path, PosesJson(result, tray, detector, part, mesh_path));
}

PosesFile PosesOf(const FrameResult& result, const std::string& detector, const PartDims& part,
                  const std::string& mesh_path) {
  PosesFile f;
  f.detector = detector;
  f.part = part;
  f.mesh_path = mesh_path;
  f.parts = result.parts;
  for (const Detection& d : result.detections) f.detections.push_back({d.box, d.score, {}});
  f.timing_ms = result.timing_ms;
  if (result.localised && result.tray_found.ok) f.X_CT = result.X_WC.inverse() * result.X_WT;
  return f;
}

PosesFile ReadPoses(const std::string& path, const TrayPrior* tray) {
  const nlohmann::json j = ReadJsonDocument(path);
  const JsonReader r(j, path);
  PosesFile f;
  f.detector = r.Text("detector");
  const JsonReader model = r.Child("model");
  f.part.radius = model.Number("radius", {0, 1, "m", true});
  f.part.length = model.Number("length", {0, 2, "m", true});
  f.mesh_path = model.Has("mesh") ? model.Text("mesh") : "";
  HoleList holes(tray ? tray->rows : kMaxTraySide, tray ? tray->cols : kMaxTraySide);
  for (const JsonReader& p : r.Items("parts")) {
    PartResult pr;
    pr.hole = holes.Read(p, "hole");
    pr.found = p.Flag("found");
    pr.detected = p.Has("detected") && p.Flag("detected");
    pr.status = StatusFromName(p.Text("status"), p);
    pr.reason = p.Has("reason") ? p.Text("reason") : "";
    pr.points = p.Has("points") ? p.Int("points", 0, std::numeric_limits<int>::max()) : 0;
    if (pr.status == PartStatus::kOk &&
        !(p.Has("X_WP") && p.Has("axis_W") && p.Has("grasp_W") && p.Has("yaw_rad"))) {
      p.Fail("status", "ok needs X_WP, axis_W, grasp_W and yaw_rad");
    }
    if (p.Has("X_WP")) {
      pr.X_WP = p.Pose("X_WP");
      pr.axis_W = p.Vector("axis_W");
      if (std::fabs(pr.axis_W.norm() - 1) > 1e-6) p.Fail("axis_W", "must be a unit vector");
    }
    if (p.Has("grasp_W")) {
      pr.grasp.p_W = p.Vector("grasp_W");
      pr.grasp.yaw = p.Number("yaw_rad", {-2 * M_PI, 2 * M_PI, "rad"});
    }
    if (p.Has("rmse_mm")) pr.rmse = p.Number("rmse_mm", {0, INFINITY, "mm"}) * 1e-3;
    f.parts.push_back(pr);
  }
  for (const JsonReader& d : r.Items("detections")) {
    const nlohmann::json& b = d.At("box");
    bool ok = b.is_array() && b.size() == 4;
    int c[4] = {};
    for (int i = 0; ok && i < 4; ++i) {
      ok = b[i].is_number_integer() && b[i].get<int64_t>() >= -kMaxImageSide &&
           b[i].get<int64_t>() <= 2 * kMaxImageSide;
      if (ok) c[i] = b[i].get<int>();
    }
    if (!ok || c[0] > c[2] || c[1] > c[3]) {
      d.Fail("box", "expected [x0, y0, x1, y1], whole pixels with x0 <= x1, y0 <= y1, each in [" +
                        std::to_string(-kMaxImageSide) + ", " + std::to_string(2 * kMaxImageSide) +
                        "]");
    }
    Detection det;
    det.box = cv::Rect(cv::Point(c[0], c[1]), cv::Point(c[2] + 1, c[3] + 1));
    det.score = d.Has("score") ? d.Number("score", {0, 1}) : 0.0;
    f.detections.push_back(det);
  }
  if (r.Has("timing_ms")) {
    const JsonReader timing = r.Child("timing_ms");
    for (const auto& [stage, value] : r.At("timing_ms").items()) {
      f.timing_ms[stage] = timing.Number(stage.c_str(), {0, INFINITY, "ms"});
    }
  }
  if (r.Has("tray") && r.Child("tray").Has("X_CT")) f.X_CT = r.Child("tray").Pose("X_CT");
  return f;
}

}  // namespace traytwin::io

#include "perception/poses_io.h"

#include "common/errors.h"
#include "perception/json_io.h"

namespace traytwin::perception {
namespace {

constexpr double kDeg = 180.0 / M_PI;

PartStatus StatusFromName(const std::string& name, const std::string& file) {
  for (PartStatus s : {PartStatus::kOk, PartStatus::kNotFound, PartStatus::kTooFewPoints,
                       PartStatus::kRansacFailed, PartStatus::kIcpDiverged, PartStatus::kFitTooPoor,
                       PartStatus::kDoesNotFit, PartStatus::kOutOfReach, PartStatus::kTrayNotFound}) {
    if (name == StatusName(s)) return s;
  }
  throw InputError(file, 0, "parts[].status", "unknown status '" + name + "'");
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
  t["correction_deg"] = f.correction_angle * kDeg;
  t["position_sigma_mm"] = f.position_sigma * 1e3;
  t["rotation_sigma_deg"] = f.rotation_sigma * kDeg;
  t["plane_points"] = f.plane_points;
  t["plane_rms_mm"] = f.plane_rms * 1e3;
  t["rim_points"] = f.rim_points;
  t["outline_points"] = f.outline_points;
  t["edge_rms_px"] = f.edge_rms_px;
  return t;
}

}  // namespace

void WritePoses(const std::string& path, const FrameResult& result, const TrayPrior& tray,
                const std::string& detector, const PartShape& part, const std::string& mesh_path) {
  nlohmann::json j;
  j["detector"] = detector;
  j["model"] = {{"radius", part.radius}, {"length", part.length}, {"mesh", mesh_path}};
  nlohmann::json parts = nlohmann::json::array();
  for (const PartResult& r : result.parts) {
    nlohmann::json p;
    p["hole"] = {r.hole[0], r.hole[1]};
    p["found"] = r.found;
    p["detected"] = r.detected;
    p["status"] = StatusName(r.status);
    p["reason"] = r.reason;
    p["points"] = r.points;
    const bool posed = r.status == PartStatus::kOk || r.status == PartStatus::kDoesNotFit ||
                       r.status == PartStatus::kOutOfReach;
    const bool ok = r.status == PartStatus::kOk;
    p["grasp_W"] = ok ? VectorToJson(r.grasp.p_W) : nlohmann::json();
    p["closing_W"] = ok ? VectorToJson(r.grasp.closing_W) : nlohmann::json();
    p["yaw_rad"] = ok ? nlohmann::json(r.grasp.yaw) : nlohmann::json();
    // a pose that only failed at the grasp is still a measured pose
    p["axis_W"] = posed ? VectorToJson(r.axis_W) : nlohmann::json();
    p["X_WP"] = posed ? PoseToJson(r.X_WP) : nlohmann::json();
    p["tilt_deg"] = posed ? nlohmann::json(r.tilt * kDeg) : nlohmann::json();
    p["grasp_width_mm"] = posed ? nlohmann::json(r.grasp.width * 1e3) : nlohmann::json();
    const bool fitted = posed || r.status == PartStatus::kFitTooPoor || r.status == PartStatus::kIcpDiverged;
    p["rmse_mm"] = fitted && std::isfinite(r.rmse) ? nlohmann::json(r.rmse * 1e3) : nlohmann::json();
    p["inlier_fraction"] = fitted ? nlohmann::json(r.inlier_fraction) : nlohmann::json();
    p["icp_iterations"] = r.icp_iterations;
    p["icp_stop"] = r.icp_stop;
    // how far the pose may be off: one standard deviation of the grasp point along the jaws'
    // closing direction, across it and vertically, and of the axis direction
    if (posed) {
      const Eigen::Vector3d up = tray.X_WT.linear().col(2);
      const Eigen::Vector3d c = r.grasp.closing_W;
      p["grasp_sigma_mm"] = {r.uncertainty.SigmaAlong(c) * 1e3, r.uncertainty.SigmaAlong(up.cross(c).normalized()) * 1e3,
                             r.uncertainty.SigmaAlong(up) * 1e3};
      p["axis_sigma_deg"] = r.uncertainty.axis_sigma * kDeg;
      p["grasp_clearance_mm"] = r.grasp_clearance * 1e3;
    } else {
      p["grasp_sigma_mm"] = p["axis_sigma_deg"] = p["grasp_clearance_mm"] = nullptr;
    }
    p["thresholds"] = ThresholdsDifferingFrom(r.thresholds, result.thresholds);
    parts.push_back(p);
  }
  j["parts"] = parts;
  nlohmann::json detections = nlohmann::json::array();
  for (size_t i = 0; i < result.detections.size(); ++i) {
    const Detection& d = result.detections[i];
    const int h = result.detection_hole[i];
    detections.push_back({{"box", {d.box.x, d.box.y, d.box.x + d.box.width - 1, d.box.y + d.box.height - 1}},
                          {"score", d.score},
                          {"hole", h >= 0 ? nlohmann::json({tray.holes[h].hole[0], tray.holes[h].hole[1]})
                                          : nlohmann::json()}});
  }
  j["detections"] = detections;
  j["sensor"] = {{"baseline_mm", result.sensor.baseline * 1e3},
                 {"subpixel_px", result.sensor.subpixel_px},
                 {"lateral_px", result.sensor.lateral_px},
                 {"depth_unit_mm", result.sensor.depth_unit * 1e3}};
  j["thresholds"] = ThresholdsToJson(result.thresholds);
  j["tray"] = TrayJson(result);
  j["timing_ms"] = result.timing_ms;
  j["units"] = "metres and radians unless the key says otherwise";
  WriteJsonFile(path, j);
}

PosesFile PosesOf(const FrameResult& result, const std::string& detector, const PartShape& part,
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

PosesFile ReadPoses(const std::string& path) {
  const nlohmann::json j = ReadJsonFile(path);
  PosesFile f;
  try {
    f.detector = j.at("detector").get<std::string>();
    f.part.radius = GetNumber(j.at("model"), "radius", path);
    f.part.length = GetNumber(j.at("model"), "length", path);
    f.mesh_path = j.at("model").value("mesh", "");
    for (const auto& p : j.at("parts")) {
      PartResult r;
      r.hole = {p.at("hole")[0].get<int>(), p.at("hole")[1].get<int>()};
      r.found = p.at("found").get<bool>();
      r.detected = p.value("detected", false);
      r.status = StatusFromName(p.at("status").get<std::string>(), path);
      r.reason = p.value("reason", "");
      r.points = p.value("points", 0);
      if (!p.at("X_WP").is_null()) {
        r.X_WP = GetPose(p, "X_WP", path);
        r.axis_W = GetVector(p, "axis_W", path);
      }
      if (!p.at("grasp_W").is_null()) {
        r.grasp.p_W = GetVector(p, "grasp_W", path);
        r.grasp.yaw = GetNumber(p, "yaw_rad", path);
      }
      if (p.contains("rmse_mm") && !p["rmse_mm"].is_null()) r.rmse = p["rmse_mm"].get<double>() * 1e-3;
      f.parts.push_back(r);
    }
    for (const auto& d : j.at("detections")) {
      Detection det;
      const auto& b = d.at("box");
      det.box = cv::Rect(cv::Point(b[0].get<int>(), b[1].get<int>()), cv::Point(b[2].get<int>() + 1, b[3].get<int>() + 1));
      det.score = d.value("score", 0.0);
      f.detections.push_back(det);
    }
    if (j.contains("timing_ms")) f.timing_ms = j["timing_ms"].get<std::map<std::string, double>>();
    if (j.contains("tray") && j["tray"].contains("X_CT") && !j["tray"]["X_CT"].is_null()) {
      f.X_CT = GetPose(j["tray"], "X_CT", path);
    }
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path, 0, "", std::string("malformed poses file: ") + e.what());
  }
  return f;
}

}  // namespace traytwin::perception

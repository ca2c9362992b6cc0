#include "perception/ground_truth.h"

#include "common/errors.h"
#include "perception/json_io.h"

namespace traytwin::perception {

GroundTruth ReadGroundTruth(const std::string& path) {
  const nlohmann::json j = ReadJsonFile(path);
  GroundTruth gt;
  gt.seed = GetInt(j, "seed", path);
  if (j.contains("X_WC") && j.contains("X_WT")) {
    gt.X_WC = GetPose(j, "X_WC", path);
    gt.X_WT = GetPose(j, "X_WT", path);
    gt.has_poses = true;
  }
  if (!j.contains("parts") || !j["parts"].is_array()) throw InputError(path, 0, "parts", "missing");
  for (const auto& p : j["parts"]) {
    PartTruth t;
    if (!p.contains("hole") || !p["hole"].is_array() || p["hole"].size() != 2) {
      throw InputError(path, 0, "parts[].hole", "expected [row, col]");
    }
    t.hole = {p["hole"][0].get<int>(), p["hole"][1].get<int>()};
    t.mask_id = GetInt(p, "mask_id", path);
    t.X_WP = GetPose(p, "X_WP", path);
    t.axis_W = GetVector(p, "axis_W", path);
    t.top_W = GetVector(p, "top_W", path);
    t.bottom_W = GetVector(p, "bottom_W", path);
    t.tilt_deg = GetNumber(p, "tilt_deg", path);
    t.requested_tilt_deg = GetNumber(p, "requested_tilt_deg", path);
    if (!p.contains("bbox") || !p["bbox"].is_array() || p["bbox"].size() != 4) {
      throw InputError(path, 0, "parts[].bbox", "expected [x0, y0, x1, y1]");
    }
    for (int i = 0; i < 4; ++i) t.bbox[i] = p["bbox"][i].get<int>();
    t.visible_fraction = GetNumber(p, "visible_fraction", path);
    t.settled = p.value("settled", true);
    t.in_hole = p.value("in_hole", true);
    gt.parts.push_back(t);
  }
  return gt;
}

void WriteGroundTruth(const std::string& path, const GroundTruth& gt) {
  nlohmann::json j;
  j["seed"] = gt.seed;
  j["frame"] = "W: origin at the tray's top-surface centre (default scene), z up; metres";
  if (gt.has_poses) {
    j["X_WC"] = PoseToJson(gt.X_WC);
    j["X_WT"] = PoseToJson(gt.X_WT);
  }
  nlohmann::json parts = nlohmann::json::array();
  for (const PartTruth& t : gt.parts) {
    nlohmann::json p;
    p["hole"] = {t.hole[0], t.hole[1]};
    p["mask_id"] = t.mask_id;
    p["X_WP"] = PoseToJson(t.X_WP);
    p["axis_W"] = VectorToJson(t.axis_W);
    p["top_W"] = VectorToJson(t.top_W);
    p["bottom_W"] = VectorToJson(t.bottom_W);
    p["tilt_deg"] = t.tilt_deg;
    p["requested_tilt_deg"] = t.requested_tilt_deg;
    p["bbox"] = {t.bbox[0], t.bbox[1], t.bbox[2], t.bbox[3]};
    p["visible_fraction"] = t.visible_fraction;
    p["settled"] = t.settled;
    p["in_hole"] = t.in_hole;
    parts.push_back(p);
  }
  j["parts"] = parts;
  WriteJsonFile(path, j);
}

}  // namespace traytwin::perception

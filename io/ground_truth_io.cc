#include "io/ground_truth_io.h"

#include <cmath>
#include <limits>
#include <map>

#include "common/errors.h"
#include "common/json_io.h"
#include "common/json_reader.h"
#include "perception/camera.h"

namespace traytwin::io {

using perception::GroundTruth;
using perception::kMaxImageSide;
using perception::kMaxTraySide;
using perception::PartTruth;
using perception::TrayPrior;

GroundTruth ReadGroundTruth(const std::string& path, const TrayPrior* tray) {
  const nlohmann::json j = ReadJsonDocument(path);
  const JsonReader r(j, path);
  GroundTruth gt;
  gt.seed = r.Int("seed", 0, std::numeric_limits<int>::max());
  if (r.Has("X_WC") && r.Has("X_WT")) {
    gt.X_WC = r.Pose("X_WC");
    gt.X_WT = r.Pose("X_WT");
    gt.has_poses = true;
  }
  HoleList holes(tray ? tray->rows : kMaxTraySide, tray ? tray->cols : kMaxTraySide);
  std::map<int, std::string> mask_ids;
  for (const JsonReader& p : r.Items("parts")) {
    PartTruth t;
    t.hole = holes.Read(p, "hole");
    t.mask_id = p.Int("mask_id", 1, 65535);
    if (const auto [it, first] = mask_ids.emplace(t.mask_id, p.Key("mask_id")); !first) {
      p.Fail("mask_id",
             std::to_string(t.mask_id) + " is given twice (first at " + it->second + ")");
    }
    t.X_WP = p.Pose("X_WP");
    t.axis_W = p.Vector("axis_W");
    if (std::fabs(t.axis_W.norm() - 1) > 1e-6) p.Fail("axis_W", "must be a unit vector");
    t.top_W = p.Vector("top_W");
    t.bottom_W = p.Vector("bottom_W");
    if (t.top_W == t.bottom_W) p.Fail("bottom_W", "is top_W: the axis end points must differ");
    t.tilt_deg = p.Number("tilt_deg", {0, 180, "deg"});
    t.requested_tilt_deg = p.Number("requested_tilt_deg", {0, 180, "deg"});
    const nlohmann::json& box = p.At("bbox");
    bool box_ok = box.is_array() && box.size() == 4;
    for (int i = 0; box_ok && i < 4; ++i) {
      box_ok = box[i].is_number_integer() && box[i].get<int64_t>() >= -1 &&
               box[i].get<int64_t>() < kMaxImageSide;
      if (box_ok) t.bbox[i] = box[i].get<int>();
    }
    const bool unseen = t.bbox == std::array<int, 4>{-1, -1, -1, -1};
    if (!box_ok || (!unseen && (t.bbox[0] < 0 || t.bbox[1] < 0 || t.bbox[0] > t.bbox[2] ||
                                t.bbox[1] > t.bbox[3]))) {
      p.Fail("bbox",
             "expected [x0, y0, x1, y1], whole pixels with 0 <= x0 <= x1 and 0 <= y0 <= y1 below " +
                 std::to_string(kMaxImageSide) + ", or all -1 (not visible)");
    }
    t.visible_fraction = p.Number("visible_fraction", {0, 1});
    t.settled = p.Has("settled") ? p.Flag("settled") : true;
    t.in_hole = p.Has("in_hole") ? p.Flag("in_hole") : true;
    gt.parts.push_back(t);
  }
  return gt;
}

nlohmann::json GroundTruthJson(const GroundTruth& gt) {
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
  return j;
}

void WriteGroundTruth(const std::string& path, const GroundTruth& gt) {
  WriteJsonFile(path, GroundTruthJson(gt));
}

}  // namespace traytwin::io

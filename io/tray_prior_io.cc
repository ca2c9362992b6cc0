#include "io/tray_prior_io.h"

#include "common/errors.h"
#include "common/json_io.h"
#include "common/json_reader.h"
#include "common/yaml_fields.h"

namespace traytwin::io {

using perception::kMaxTraySide;
using perception::TrayHole;
using perception::TrayPrior;

TrayPrior ReadTrayPrior(const std::string& path) {
  const nlohmann::json j = ReadJsonDocument(path);
  const JsonReader r(j, path);
  TrayPrior t;
  t.rows = r.Int("rows", 1, kMaxTraySide);
  t.cols = r.Int("cols", 1, kMaxTraySide);
  t.pitch = r.Number("pitch", {0, 1, "m", true});
  t.hole_diameter = r.Number("hole_diameter", {0, t.pitch, "m (below the pitch)", true, true});
  t.hole_depth = r.Number("hole_depth", {0, 1, "m", true});
  t.X_WT = r.Pose("X_WT");
  // 0 or absent: unknown
  if (r.Has("margin")) t.margin = r.Number("margin", {0, 1, "m"});
  if (r.Has("thickness")) t.thickness = r.Number("thickness", {0, 1, "m"});
  if (t.thickness > 0 && t.hole_depth >= t.thickness) {
    r.Fail("hole_depth", "a blind hole " + yaml::FormatNumber(t.hole_depth) +
                             " m deep does not fit a " + yaml::FormatNumber(t.thickness) +
                             " m thick tray; allowed below the thickness");
  }
  HoleList seen(t.rows, t.cols);
  for (const JsonReader& h : r.Items("holes")) {
    TrayHole hole;
    hole.hole = {h.Int("row", 0, t.rows - 1), h.Int("col", 0, t.cols - 1)};
    seen.Add(h, "", hole.hole);
    hole.p_W = h.Vector("p_W");
    t.holes.push_back(hole);
  }
  if (static_cast<int>(t.holes.size()) != t.rows * t.cols) {
    r.Fail("holes", "lists " + std::to_string(t.holes.size()) + " holes for a " +
                        std::to_string(t.rows) + "x" + std::to_string(t.cols) +
                        " tray; every hole once");
  }
  return t;
}

void WriteTrayPrior(const std::string& path, const TrayPrior& t) {
  nlohmann::json j;
  j["rows"] = t.rows;
  j["cols"] = t.cols;
  j["pitch"] = t.pitch;
  j["hole_diameter"] = t.hole_diameter;
  j["hole_depth"] = t.hole_depth;
  j["margin"] = t.margin;
  j["thickness"] = t.thickness;
  j["X_WT"] = PoseToJson(t.X_WT);
  j["units"] = "metres";
  nlohmann::json holes = nlohmann::json::array();
  for (const TrayHole& h : t.holes) {
    holes.push_back({{"row", h.hole[0]}, {"col", h.hole[1]}, {"p_W", VectorToJson(h.p_W)}});
  }
  j["holes"] = holes;
  WriteJsonFile(path, j);
}

}  // namespace traytwin::io

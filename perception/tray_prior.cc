#include "perception/tray_prior.h"

#include "common/errors.h"
#include "perception/json_io.h"

namespace traytwin::perception {

TrayPrior ReadTrayPrior(const std::string& path) {
  const nlohmann::json j = ReadJsonFile(path);
  TrayPrior t;
  t.rows = GetInt(j, "rows", path);
  t.cols = GetInt(j, "cols", path);
  t.pitch = GetNumber(j, "pitch", path);
  t.hole_diameter = GetNumber(j, "hole_diameter", path);
  t.hole_depth = GetNumber(j, "hole_depth", path);
  t.X_WT = GetPose(j, "X_WT", path);
  if (j.contains("margin")) t.margin = GetNumber(j, "margin", path);
  if (j.contains("thickness")) t.thickness = GetNumber(j, "thickness", path);
  if (!j.contains("holes") || !j["holes"].is_array()) throw InputError(path, 0, "holes", "missing");
  for (const auto& h : j["holes"]) {
    TrayHole hole;
    hole.hole = {GetInt(h, "row", path), GetInt(h, "col", path)};
    hole.p_W = GetVector(h, "p_W", path);
    t.holes.push_back(hole);
  }
  if (static_cast<int>(t.holes.size()) != t.rows * t.cols) {
    throw InputError(path, 0, "holes",
                     "lists " + std::to_string(t.holes.size()) + " holes for a " +
                         std::to_string(t.rows) + "x" + std::to_string(t.cols) + " tray");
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

}  // namespace traytwin::perception

#include "sim/scene.h"

// The checks of a loaded scene that its field lists' ranges cannot make: values that must agree
// with one another (the hole with the part, the tilt with the hole, the arm with the tray, the
// camera with what it must see), each refused naming its key and its line.

#include <algorithm>
#include <cmath>
#include <map>

#include "common/errors.h"
#include "common/units.h"
#include "control/scara_model.h"
#include "sim/cell_limits.h"
#include "sim/layout.h"
#include "sim/part_geometry.h"
#include "sim/perception_limits.h"
#include "sim/tilt_geometry.h"

namespace traytwin::sim {

namespace {

// lengths that agree to this are equal: a value written in millimetres is not exact in metres
// (9 mm is not 7 mm + 2 mm in binary)
constexpr double kLengthTolerance = 1e-9;

std::string Mm(double metres) { return yaml::FormatNumber(std::round(metres * 1e4) / 10); }
std::string Deg(double radians) {
  return yaml::FormatNumber(std::round(radians * 1800 / kPi) / 10);
}

// Throws for `key`, citing its line (or the line of its section when it took the default).
[[noreturn]] void Refuse(const yaml::SourceMap& source, const std::string& key,
                         const std::string& message) {
  int line = source.LineOf(key);
  for (std::string k = key; line == 0 && k.find('.') != std::string::npos;) {
    k = k.substr(0, k.rfind('.'));
    line = source.LineOf(k);
  }
  throw InputError(source.file(), line, key, message);
}

std::string HoleText(const yaml::Cell& c) {
  return "hole [" + std::to_string(c[0]) + ", " + std::to_string(c[1]) + "]";
}

// The line of item `i` of the cell list `key`, or of the list when unknown (an override).
int ItemLine(const yaml::SourceMap& src, const std::string& key, size_t i) {
  const int line = src.LineOf(key + "[" + std::to_string(i) + "]");
  return line ? line : src.LineOf(key);
}

std::string LineText(int line) { return line ? "line " + std::to_string(line) : "no line"; }

// Every cell of the lists inside the tray, and no hole named twice, in one list or across
// them (a hole both filled and empty).
void CheckCellLists(
    const Scene& s, const yaml::SourceMap& src,
    const std::vector<std::pair<std::string, const std::vector<yaml::Cell>*>>& lists) {
  std::map<yaml::Cell, std::pair<std::string, int>> seen;  // the list and the line that named it
  for (const auto& [key, cells] : lists) {
    for (size_t i = 0; i < cells->size(); ++i) {
      const yaml::Cell& c = (*cells)[i];
      const int line = ItemLine(src, key, i);
      if (c[0] < 0 || c[0] >= s.tray.rows || c[1] < 0 || c[1] >= s.tray.cols) {
        throw InputError(src.file(), line, key,
                         HoleText(c) + " is outside the tray; rows 0-" +
                             std::to_string(s.tray.rows - 1) + ", cols 0-" +
                             std::to_string(s.tray.cols - 1));
      }
      const auto [it, first] = seen.emplace(c, std::make_pair(key, line));
      if (first) continue;
      const auto& [other_key, other_line] = it->second;
      if (other_key == key) {
        throw InputError(src.file(), line, key,
                         HoleText(c) + " is listed twice (first on " + LineText(other_line) + ")");
      }
      throw InputError(src.file(), line, key,
                       HoleText(c) + " is in both " + other_key + " (" + LineText(other_line) +
                           ") and " + key + " (" + LineText(line) +
                           "); a hole is either filled or empty");
    }
  }
}

void CheckCamera(const Scene& s, const yaml::SourceMap& src) {
  const CameraConfig& cam = s.camera;
  if (cam.znear >= cam.zfar) {
    Refuse(src, "camera.zfar_mm", "must be beyond znear_mm (" + Mm(cam.znear) + ")");
  }
  if (cam.zfar / cam.depth_unit > 65535) {
    Refuse(src, "camera.depth_unit_mm",
           "a 16-bit depth.png cannot hold zfar " + Mm(cam.zfar) + " mm at this unit; allowed [" +
               yaml::FormatNumber(cam.zfar / 65535 * 1000) + ", 10] mm");
  }
  // every corner of the tray's top surface must be in view and between znear and zfar
  const Eigen::Isometry3d X_WT = TrayPose(s.tray);
  const Eigen::Isometry3d X_CW = CameraPose(cam, X_WT).inverse();
  const perception::CameraIntrinsics k = CameraIntrinsicsOf(cam);
  const double hx = 0.5 * s.tray.cols * s.tray.pitch + s.tray.margin;
  const double hy = 0.5 * s.tray.rows * s.tray.pitch + s.tray.margin;
  for (double sx : {-1.0, 1.0}) {
    for (double sy : {-1.0, 1.0}) {
      const Eigen::Vector3d p_C = X_CW * (X_WT * Eigen::Vector3d(sx * hx, sy * hy, 0));
      const bool in_depth = p_C.z() > cam.znear && p_C.z() < cam.zfar;
      if (!in_depth || !k.Contains(k.Project(p_C))) {
        Refuse(src, "camera",
               "the tray is not wholly in view between znear and zfar (corner at " + Mm(p_C.z()) +
                   " mm depth" + (in_depth ? ", outside the image" : "") +
                   "); change distance_mm, tilt_deg, target_mm or fovy_deg");
      }
    }
  }
}

void CheckRobot(const Scene& s, const PartDims& part, const yaml::SourceMap& src) {
  const control::ScaraModel m = ScaraModelOf(s);
  const double part_top = part.length - s.tray.hole_depth;  // above the tray surface
  const double tray_z = s.tray.position.z();
  const double lowest_needed = tray_z + part_top - s.gripper.pad_height;
  const double highest_needed = tray_z + part_top + 0.02;
  if (m.ToolBottomZ() > lowest_needed || m.ToolTopZ() < highest_needed) {
    Refuse(src, "robot.column_height_mm",
           "the finger tips travel from " + Mm(m.ToolBottomZ() - tray_z) + " to " +
               Mm(m.ToolTopZ() - tray_z) + " mm above the tray; they must reach from " +
               Mm(lowest_needed - tray_z) + " (a pad's height below the part tops) to " +
               Mm(highest_needed - tray_z) + " mm (20 mm above them)");
  }
  const Eigen::Isometry3d X_WT = TrayPose(s.tray);
  for (int r = 0; r < s.tray.rows; ++r) {
    for (int c = 0; c < s.tray.cols; ++c) {
      control::ToolPose target;
      target.p_W = X_WT * HoleCentreInTray(s.tray, r, c);
      target.p_W.z() = tray_z + part_top - 0.5 * s.gripper.pad_height;
      const control::IkResult ik = control::InverseKinematics(m, target);
      if (!ik.ok) {
        Refuse(src, "robot.base_position_mm",
               "hole [" + std::to_string(r) + ", " + std::to_string(c) +
                   "] is out of the arm's reach: " + ik.reason);
      }
    }
  }
}

// The picked part must clear the others on its way to the drop-off, and the drop-off must be
// in reach.
void CheckPick(const Scene& s, const PartDims& part, const yaml::SourceMap& src) {
  const control::ScaraModel m = ScaraModelOf(s);
  const double tray_z = s.tray.position.z();
  const double tops = tray_z + part.length - s.tray.hole_depth;
  // held by its top end, a carried part hangs at most its length less a pad below the tool
  const double hang = std::max(0.0, part.length - s.gripper.pad_height);
  const double carry = tops + s.pick.travel_clearance + hang;
  if (carry > m.ToolTopZ() + 1e-9) {
    const double most = m.ToolTopZ() - tops - hang;
    Refuse(src, "pick.travel_clearance_mm",
           Mm(s.pick.travel_clearance) +
               " would carry the part higher than the quill lifts (the finger tips rise " +
               Mm(m.ToolTopZ() - tray_z) + " mm above the tray, the part hangs " + Mm(hang) +
               " mm below them); " +
               (most >= 1e-3 ? "allowed [1, " + Mm(most) + "]"
                             : std::string("raise robot.column_height_mm")));
  }
  control::ToolPose drop;
  drop.p_W = s.pick.dropoff;
  drop.p_W.z() = std::max(drop.p_W.z(), carry);
  const control::IkResult ik = control::InverseKinematics(m, drop);
  if (!ik.ok) {
    Refuse(src, "pick.dropoff_mm",
           "the drop-off at the carrying height " + Mm(drop.p_W.z()) +
               " mm is out of the arm's reach: " + ik.reason);
  }
}

// The windows that must have a centre pixel: odd sides.
void CheckOddWindows(const Scene& s, const yaml::SourceMap& src) {
  struct OddKey {
    const char* key;
    int side;
    const char* range;
  };
  for (const OddKey& k :
       {OddKey{"camera.stereo.window_px", s.camera.stereo.window_px, "[3, 21]"},
        OddKey{"camera.stereo.normalise_px", s.camera.stereo.normalise_px, "[3, 21]"},
        OddKey{"camera.noise.correlation_px", s.camera.noise.correlation_px, "[1, 31]"},
        OddKey{"camera.noise.window_px", s.camera.noise.window_px, "[1, 21]"}}) {
    if (k.side % 2 == 0) {
      Refuse(src, k.key,
             std::to_string(k.side) + " has no centre pixel; allowed: odd values in " + k.range);
    }
  }
}

// The hole must take the part with clearance and leave walls and a floor; the part must stand
// out of it far enough to grip; the gripper must open over it.
void CheckHoles(const Scene& s, const PartDims& part, const yaml::SourceMap& src) {
  const TrayConfig& t = s.tray;
  const double d = 2 * part.radius;
  if (t.hole_diameter < d + 2e-4 - kLengthTolerance) {
    Refuse(src, "tray.hole_diameter_mm",
           Mm(t.hole_diameter) + " leaves no clearance for a " + Mm(d) + " mm part; allowed [" +
               Mm(d + 2e-4) + ", " + Mm(t.pitch - 2e-3) + "]");
  }
  if (t.pitch < t.hole_diameter + 2e-3 - kLengthTolerance) {
    Refuse(src, "tray.pitch_mm",
           Mm(t.pitch) + " leaves walls under 2 mm between " + Mm(t.hole_diameter) +
               " mm holes; allowed [" + Mm(t.hole_diameter + 2e-3) + ", 200]");
  }
  if (t.hole_depth > t.thickness - 2e-3 + kLengthTolerance) {
    Refuse(src, "tray.hole_depth_mm",
           Mm(t.hole_depth) + " leaves a floor under 2 mm in a " + Mm(t.thickness) +
               " mm tray; allowed [" + Mm(part.radius) + ", " + Mm(t.thickness - 2e-3) + "]");
  }
  if (t.hole_depth < part.radius) {
    Refuse(src, "tray.hole_depth_mm",
           Mm(t.hole_depth) + " is shallower than the part's radius; allowed [" + Mm(part.radius) +
               ", " + Mm(t.thickness - 2e-3) + "]");
  }
  if (part.length < t.hole_depth + kMinGripLength - kLengthTolerance) {
    Refuse(src, s.part.shape == PartKind::kMesh ? "part.mesh" : "part.length_mm",
           "a part " + Mm(part.length) + " mm long stands less than 3 mm out of a " +
               Mm(t.hole_depth) + " mm deep hole, too little to grip; allowed length >= " +
               Mm(t.hole_depth + kMinGripLength) + " mm");
  }
  if (d >= s.gripper.opening - 1e-3) {
    Refuse(src, "gripper.opening_mm",
           Mm(s.gripper.opening) + " does not open over a " + Mm(d) +
               " mm part with 0.5 mm to spare on each side; allowed >= " + Mm(d + 1e-3));
  }
}

// The parts' jitter must keep them off the hole wall, and the filled and empty holes must be
// in the tray, each named once.
void CheckOccupancy(const Scene& s, const PartDims& part, const yaml::SourceMap& src) {
  const TrayConfig& t = s.tray;
  const double clearance = t.hole_diameter / 2 - part.radius - kRimGap;
  if (s.occupancy.position_jitter > clearance + kLengthTolerance) {
    Refuse(src, "occupancy.position_jitter_mm",
           Mm(s.occupancy.position_jitter) + " would push parts into the hole wall; allowed [0, " +
               Mm(std::max(0.0, clearance)) + "]");
  }
  if (!s.occupancy.filled.empty() && s.occupancy.fill_fraction != 1.0) {
    Refuse(src, "occupancy.fill_fraction", "give either fill_fraction or a list of filled holes");
  }
  CheckCellLists(
      s, src, {{"occupancy.filled", &s.occupancy.filled}, {"occupancy.empty", &s.occupancy.empty}});
}

// The tilt's range must be one a part can lean at in its hole, on a seat within its cell.
void CheckTilt(const Scene& s, const PartDims& part, const yaml::SourceMap& src) {
  const TrayConfig& t = s.tray;
  const double d = 2 * part.radius;
  if (s.tilt.min > s.tilt.max) {
    Refuse(src, "tilt.min_deg", Deg(s.tilt.min) + " is above max_deg " + Deg(s.tilt.max));
  }
  const double max_tilt = MaxTilt({t.hole_diameter / 2, t.hole_depth}, part);
  if (s.tilt.fraction > 0 && s.tilt.max > max_tilt) {
    Refuse(src, "tilt.max_deg",
           Deg(s.tilt.max) + " is impossible: a " + Mm(d) + " x " + Mm(part.length) +
               " mm part in a " + Mm(t.hole_diameter) + " mm hole " + Mm(t.hole_depth) +
               " mm deep leans at most " + Deg(max_tilt) + " deg; allowed [0, " + Deg(max_tilt) +
               "] (a wider or shallower hole allows more)");
  }
  // the seat under a tilted part must stay within its own cell
  const double seat_half = t.hole_diameter / 2 / std::cos(s.tilt.max);
  if (s.tilt.fraction > 0 && seat_half > t.pitch - t.hole_diameter / 2 - 1e-3) {
    Refuse(src, "tilt.max_deg",
           Deg(s.tilt.max) + " needs a seat wider than the walls between holes allow at pitch " +
               Mm(t.pitch) + " mm");
  }
}

}  // namespace

void ValidateScene(const Scene& s, const yaml::SourceMap& src) {
  const std::string file = src.file();
  const int mesh_line =
      src.LineOf("part.mesh") ? src.LineOf("part.mesh") : src.LineOf("part.shape");
  const PartGeometry geometry = ResolvePartGeometry(s.part, s.base_dir, file, mesh_line);
  const PartDims& part = geometry.dims;

  if (const yaml::FieldError e = s.perception.Validate()) Refuse(src, "perception." + e.key, e.why);
  CheckOddWindows(s, src);
  CheckHoles(s, part, src);
  CheckOccupancy(s, part, src);
  CheckTilt(s, part, src);
  if (s.physics.contact_timeconst < 2 * s.physics.timestep) {
    Refuse(src, "physics.contact_timeconst_ms",
           yaml::FormatNumber(s.physics.contact_timeconst * 1000) +
               " is below twice the timestep; allowed >= " +
               yaml::FormatNumber(2 * s.physics.timestep * 1000));
  }
  if (std::fabs(s.robot.park_j1) > s.robot.j1_limit ||
      std::fabs(s.robot.park_j2) > s.robot.j2_limit ||
      std::fabs(s.robot.park_j4) > s.robot.j4_limit) {
    Refuse(src, "robot.park_j1_deg", "the parked pose lies outside the joint limits");
  }
  const double gripper_stack = 0.025 + s.gripper.pad_height;  // housing and pads
  if (s.robot.tool_length < gripper_stack + 0.01) {
    Refuse(src, "robot.tool_length_mm",
           Mm(s.robot.tool_length) +
               " leaves under 10 mm of quill above the gripper (25 mm housing + " +
               Mm(s.gripper.pad_height) + " mm pads); allowed >= " + Mm(gripper_stack + 0.01));
  }
  if (const std::optional<LimitViolation> v = CheckCellLimits(s, part))
    Refuse(src, v->key, v->message);
  CheckCamera(s, src);
  CheckRobot(s, part, src);
  CheckPick(s, part, src);
  if (const std::optional<LimitViolation> v = CheckPerceptionLimits(s, part))
    Refuse(src, v->key, v->message);
}

void CheckScene(const Scene& scene) {
  if (const yaml::FieldError e = yaml::CheckFields(scene)) throw InputError("", 0, e.key, e.why);
  ValidateScene(scene, yaml::SourceMap());
}

}  // namespace traytwin::sim

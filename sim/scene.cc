#include "sim/scene.h"

#include <algorithm>
#include <filesystem>

#include "common/errors.h"
#include "common/input_checks.h"
#include "sim/depth_sensor.h"

namespace traytwin::sim {

using yaml::FieldVisitor;
using yaml::Range;
using yaml::Unit;

void TrayConfig::Fields(FieldVisitor& v) {
  v.Integer("rows", &rows, {1, 32}, "rows of holes (rows x cols at most 256, see docs)");
  v.Integer("cols", &cols, {1, 32}, "columns of holes");
  v.Number("pitch_mm", &pitch, Unit::kMm, {5, 200}, "centre-to-centre distance of holes");
  v.Number("hole_diameter_mm", &hole_diameter, Unit::kMm, {2, 150}, "diameter of each hole");
  v.Number("hole_depth_mm", &hole_depth, Unit::kMm, {1, 200}, "depth of each blind hole");
  v.Number("thickness_mm", &thickness, Unit::kMm, {2, 250}, "tray thickness");
  v.Number("margin_mm", &margin, Unit::kMm, {0, 200}, "border beyond the outer hole cells");
  v.Vector3("color_rgb", &color, Unit::kNone, {0, 1}, "tray colour, RGB 0-1");
  v.Vector3("position_mm", &position, Unit::kMm, {-5000, 5000},
            "centre of the tray's top surface in the world");
  v.Number("yaw_deg", &yaw, Unit::kDeg, {-180, 180}, "tray rotation about the world z axis");
  v.Integer("wall_segments", &wall_segments, {8, 64},
            "flat wall pieces approximating each round hole for collisions");
}

void PartConfig::Fields(FieldVisitor& v) {
  v.Enum("shape", &shape, {"cylinder", "mesh"}, "primitive cylinder or a mesh file");
  v.Number("diameter_mm", &diameter, Unit::kMm, {1, 100}, "cylinder diameter");
  v.Number("length_mm", &length, Unit::kMm, {2, 300}, "cylinder length along its axis");
  v.Text("mesh", &mesh, "STL or OBJ file, z = central axis (scene folder, then assets/)");
  v.Number("mesh_scale", &mesh_scale, Unit::kNone, {1e-6, 1e3}, "metres per mesh file unit");
  v.Number("mass_g", &mass, Unit::kGram, {0.01, 10000},
           "mass of one part (at least what the pads' squeeze allows, see docs)");
  v.Number("friction", &friction, Unit::kNone, {0.05, 3}, "sliding friction coefficient");
  v.Vector3("color_rgb", &color, Unit::kNone, {0, 1}, "part colour, RGB 0-1 (dark: low albedo)");
  v.Number("specular", &specular, Unit::kNone, {0, 1}, "specular reflectance 0-1");
}

void OccupancyConfig::Fields(FieldVisitor& v) {
  v.Number("fill_fraction", &fill_fraction, Unit::kNone, {0, 1},
           "fraction of holes holding a part, chosen at random from the seed");
  v.CellList("filled", &filled, "exactly these holes hold parts (overrides fill_fraction)");
  v.CellList("empty", &empty, "holes forced empty");
  v.Number("position_jitter_mm", &position_jitter, Unit::kMm, {0, 50},
           "largest offset of an upright part from its hole centre");
}

void TiltConfig::Fields(FieldVisitor& v) {
  v.Number("fraction", &fraction, Unit::kNone, {0, 1}, "fraction of parts that are tilted");
  v.Number("min_deg", &min, Unit::kDeg, {0, 60}, "smallest tilt of a tilted part");
  v.Number("max_deg", &max, Unit::kDeg, {0, 60},
           "largest tilt of a tilted part (bounded by the hole, see docs)");
}

void DepthNoiseConfig::Fields(FieldVisitor& v) {
  v.Number("baseline_mm", &baseline, Unit::kMm, {1, 500}, "stereo baseline (D415: 55)");
  v.Number("subpixel_px", &subpixel_px, Unit::kPixel, {0, 2},
           "disparity error; sigma_z = z^2 subpixel / (fx baseline)");
  v.Number("lateral_px", &lateral_px, Unit::kPixel, {0, 5}, "lateral jitter of depth samples");
  v.Number("edge_jump_mm", &edge_jump, Unit::kMm, {0.1, 1000},
           "depth step between neighbours that counts as an edge");
  v.Number("edge_dropout", &edge_dropout, Unit::kNone, {0, 1},
           "probability of no depth on an edge pixel");
  v.Number("dark_luminance", &dark_luminance, Unit::kNone, {0, 1},
           "colour luminance below which IR return drops");
  v.Number("dark_dropout", &dark_dropout, Unit::kNone, {0, 1},
           "probability of no depth on a black surface");
  v.Number("dropout", &dropout, Unit::kNone, {0, 1}, "probability of no depth on any surface");
  v.Integer("correlation_px", &correlation_px, {1, 31},
            "window over which neighbours share their axial noise, odd (1: independent)");
  v.Number("fattening_px", &fattening_px, Unit::kPixel, {0, 4.5},
           "mean width a nearer surface is widened by at a depth edge");
  v.Integer("window_px", &window_px, {1, 21},
            "matching window each pixel's disparity is blended over where it spans under 2 px, odd "
            "(1: none)");
  v.Number("texture_px", &texture_px, Unit::kPixel, {0, 50},
           "dot spacing the window's weights follow (0: even)");
}

std::optional<DepthModel> DepthModelNamed(const std::string& name) {
  for (DepthModel model : {DepthModel::kIdeal, DepthModel::kD415, DepthModel::kStereo}) {
    if (name == DepthModelName(model)) return model;
  }
  return std::nullopt;
}

const char* DepthModelName(DepthModel model) {
  switch (model) {
    case DepthModel::kIdeal:
      return "ideal";
    case DepthModel::kD415:
      return "d415";
    case DepthModel::kStereo:
      return "stereo";
  }
  return "?";
}

void StereoConfig::Fields(FieldVisitor& v) {
  v.Number("baseline_mm", &baseline, Unit::kMm, {10, 500}, "left to right imager (D415: 55)");
  v.Number("color_offset_mm", &color_offset, Unit::kMm, {-500, 500},
           "left imager to the colour camera along x (D415: 15)");
  v.Number("projector_offset_mm", &projector_offset, Unit::kMm, {-500, 500},
           "left imager to the dot projector along x");
  v.Number("dot_spacing_px", &dot_spacing_px, Unit::kPixel, {2, 50},
           "mean spacing of the projected dots");
  v.Number("dot_sigma_px", &dot_sigma_px, Unit::kPixel, {0.3, 5},
           "standard deviation of a dot's spot");
  v.Number("speckle_contrast", &speckle_contrast, Unit::kNone, {0, 1},
           "laser speckle: std over mean of the pattern's light per pixel");
  v.Number("ambient_ratio", &ambient_ratio, Unit::kNone, {0, 100},
           "ambient IR over the pattern's mean irradiance at 1 m");
  v.Number("full_well_e", &full_well_e, Unit::kNone, {100, 1e6},
           "pixel full-well capacity, electrons");
  v.Number("read_noise_e", &read_noise_e, Unit::kNone, {0, 1000}, "read noise, electrons");
  v.Number("exposure_level", &exposure_level, Unit::kNone, {0.05, 1},
           "auto-exposure: the IR image's 99th percentile as a fraction of full scale");
  v.Integer("window_px", &window_px, {3, 21}, "matching window side, odd (D4 census: 9)");
  v.Integer("normalise_px", &normalise_px, {3, 21},
            "neighbourhood each IR intensity is normalised in before matching, odd");
  v.Integer("search_px", &search_px, {16, 256}, "disparities searched (D4: 128)");
  v.Integer("disparity_shift_px", &disparity_shift_px, {0, 1000}, "disparity shift (D4: 0)");
  v.Integer("uniqueness_percent", &uniqueness_percent, {0, 100},
            "best cost must be this far below the second best");
}

void CameraConfig::Fields(FieldVisitor& v) {
  v.Integer("width", &width, {16, 4096}, "image width");
  v.Integer("height", &height, {16, 4096}, "image height");
  v.Number("fovy_deg", &fovy, Unit::kDeg, {5, 150},
           "vertical field of view (42 gives a D415's 69 deg horizontal at 16:9)");
  v.Number("distance_mm", &distance, Unit::kMm, {50, 5000}, "camera to target point");
  v.Number("tilt_deg", &tilt, Unit::kDeg, {0, 80}, "optical axis off the tray normal");
  v.Number("azimuth_deg", &azimuth, Unit::kDeg, {-360, 360},
           "direction of the camera from the target about the tray z axis");
  v.Number("roll_deg", &roll, Unit::kDeg, {-180, 180}, "rotation about the optical axis");
  v.Vector3("target_mm", &target, Unit::kMm, {-5000, 5000}, "point looked at, tray frame");
  v.Number("znear_mm", &znear, Unit::kMm, {10, 10000}, "nearest rendered depth");
  v.Number("zfar_mm", &zfar, Unit::kMm, {20, 20000}, "farthest rendered depth");
  v.Number("depth_unit_mm", &depth_unit, Unit::kMm, {0.01, 10}, "metres per depth.png unit, in mm");
  v.Enum("depth_model", &depth_model, {"ideal", "d415", "stereo"},
         "sensor model for depth: exact, parametric D415 noise, or rendered active stereo");
  v.Section(
      "noise", [this](FieldVisitor& f) { noise.Fields(f); }, "d415 depth noise");
  v.Section(
      "stereo", [this](FieldVisitor& f) { stereo.Fields(f); }, "stereo depth model");
}

void RobotConfig::Fields(FieldVisitor& v) {
  ScaraModel::Fields(v);
  v.Number("park_j1_deg", &park_j1, Unit::kDeg, {-180, 180}, "J1 when parked");
  v.Number("park_j2_deg", &park_j2, Unit::kDeg, {-170, 170}, "J2 when parked");
  v.Number("park_j4_deg", &park_j4, Unit::kDeg, {-720, 720}, "J4 when parked");
  limits.Fields(v);
}

void GripperConfig::Fields(FieldVisitor& v) {
  GripperShape::Fields(v);
  v.Number("force_n", &force, Unit::kNone, {0.1, 1000},
           "largest closing force per finger, N (at most what the part's mass allows, see docs)");
  v.Number("friction", &friction, Unit::kNone, {0.05, 3}, "pad friction coefficient");
  v.Number("closing_speed_mm_s", &closing_speed, Unit::kMmPerS, {1, 2000},
           "speed of each pad while closing or opening");
}

void PhysicsConfig::Fields(FieldVisitor& v) {
  v.Number("timestep_ms", &timestep, Unit::kMs, {0.1, 10}, "physics step");
  v.Number("contact_timeconst_ms", &contact_timeconst, Unit::kMs, {0.2, 20},
           "contact stiffness as a time constant; at least twice the step (softer contacts let the "
           "parts sink and creep, see docs)");
  v.Number("settle_speed_mm_s", &settle_speed, Unit::kMmPerS, {0.05, 1000},
           "a part slower than this is at rest (resting parts creep up to 0.02 mm/s on soft "
           "contacts) ...");
  v.Number("settle_angular_speed_deg_s", &settle_angular_speed, Unit::kDegPerS, {0.1, 1000},
           "... and turning slower than this (they turn up to 0.03 deg/s)");
  v.Number("settle_hold_s", &settle_hold, Unit::kSecond, {0, 10},
           "how long every part must stay at rest");
  v.Number("settle_max_s", &settle_max, Unit::kSecond, {0.01, 60},
           "longest settling; parts still moving are reported");
}

void LightingConfig::Fields(FieldVisitor& v) {
  v.Number("ambient", &ambient, Unit::kNone, {0, 1}, "ambient light intensity");
  v.Number("diffuse", &diffuse, Unit::kNone, {0, 1}, "overhead light intensity");
  v.Number("headlight", &headlight, Unit::kNone, {0, 1}, "light from the camera position");
}

void Scene::Fields(FieldVisitor& v) {
  v.Integer("seed", &seed, {0, 2147483647}, "every random choice derives from it");
  v.Section(
      "tray", [this](FieldVisitor& f) { tray.Fields(f); }, "charging tray");
  v.Section(
      "part", [this](FieldVisitor& f) { part.Fields(f); }, "the parts in the holes");
  v.Section(
      "occupancy", [this](FieldVisitor& f) { occupancy.Fields(f); }, "which holes are filled");
  v.Section(
      "tilt", [this](FieldVisitor& f) { tilt.Fields(f); }, "tilted parts");
  v.Section(
      "camera", [this](FieldVisitor& f) { camera.Fields(f); }, "RGB-D camera");
  v.Section(
      "robot", [this](FieldVisitor& f) { robot.Fields(f); }, "SCARA arm");
  v.Section(
      "gripper", [this](FieldVisitor& f) { gripper.Fields(f); }, "parallel gripper");
  v.Section(
      "physics", [this](FieldVisitor& f) { physics.Fields(f); }, "simulation");
  v.Section(
      "lighting", [this](FieldVisitor& f) { lighting.Fields(f); }, "lights");
  v.Section(
      "perception", [this](FieldVisitor& f) { perception.Fields(f); }, "perception pipeline");
  v.Section(
      "pick", [this](FieldVisitor& f) { pick.Fields(f); }, "pick sequence and its scoring");
  v.Section(
      "calibration", [this](FieldVisitor& f) { calibration.Fields(f); },
      "calibration errors of what perception is given");
}

void CalibrationConfig::Fields(FieldVisitor& v) {
  v.Number("camera_position_error_mm", &camera_position_error, Unit::kMm, {0, 100},
           "the camera pose perception is given is this far off (hand-eye error)");
  v.Number("camera_rotation_error_deg", &camera_rotation_error, Unit::kDeg, {0, 10},
           "... and turned this much about its optical centre");
  v.Number("tray_position_error_mm", &tray_position_error, Unit::kMm, {0, 100},
           "the tray pose (hole array) perception is given is this far off");
  v.Number("tray_rotation_error_deg", &tray_rotation_error, Unit::kDeg, {0, 10},
           "... and turned this much about the tray's centre");
}

perception::PerceptionOptions PerceptionOptionsOf(const Scene& scene) {
  perception::PerceptionOptions o = scene.perception;
  const perception::DepthNoise n = PerceivedDepthNoise(scene.camera);
  if (!o.sensor.baseline) o.sensor.baseline = n.baseline;
  if (!o.sensor.subpixel_px) o.sensor.subpixel_px = n.subpixel_px;
  if (!o.sensor.lateral_px) o.sensor.lateral_px = n.lateral_px;
  if (!o.sensor.correlation_px) o.sensor.correlation_px = n.correlation_px;
  if (!o.sensor.window_px) o.sensor.window_px = n.window_px;
  return o;
}

GripperShape GripperShapeOf(const Scene& scene) { return scene.gripper; }

control::ScaraModel ScaraModelOf(const Scene& s) { return s.robot; }

Scene LoadSceneText(const std::string& text, const std::string& name, const std::string& base_dir) {
  Scene scene;
  const yaml::SourceMap source =
      yaml::LoadText(text, name, [&scene](FieldVisitor& v) { scene.Fields(v); });
  scene.base_dir = base_dir;
  ValidateScene(scene, source);
  return scene;
}

Scene LoadScene(const std::string& file) {
  Scene scene;
  const yaml::SourceMap source =
      yaml::LoadFile(file, [&scene](FieldVisitor& v) { scene.Fields(v); });
  scene.base_dir = std::filesystem::path(file).parent_path().string();
  ValidateScene(scene, source);
  return scene;
}

std::string SaveScene(const Scene& scene) {
  Scene copy = scene;
  return yaml::Save([&copy](FieldVisitor& v) { copy.Fields(v); });
}

std::vector<std::string> SceneKeys() {
  Scene defaults;
  return yaml::Keys([&defaults](FieldVisitor& v) { defaults.Fields(v); });
}

Scene LoadSceneWithOverrides(const std::string& file, const std::vector<SceneOverride>& overrides,
                             const std::string& name) {
  return LoadSceneTextWithOverrides(ReadRegularFile(file), overrides, name,
                                    std::filesystem::path(file).parent_path().string());
}

Scene LoadSceneTextWithOverrides(std::string yaml, const std::vector<SceneOverride>& overrides,
                                 const std::string& name, const std::string& base_dir) {
  const std::vector<std::string> keys = SceneKeys();
  for (const SceneOverride& o : overrides) {
    if (std::find(keys.begin(), keys.end(), o.key) == keys.end()) {
      throw InputError(name, 0, o.key, "is not a scene key (traytwin scene --schema lists them)");
    }
    yaml = yaml::Override(yaml, name, o.key, o.value);
  }
  return LoadSceneText(yaml, name, base_dir);
}

std::string DescribeSceneSchema() {
  Scene defaults;
  return "| key | default | unit | allowed | meaning |\n|---|---|---|---|---|\n" +
         yaml::Describe([&defaults](FieldVisitor& v) { defaults.Fields(v); });
}

}  // namespace traytwin::sim

#pragma once
/// The scene: everything that describes one simulated cell, as loaded from a YAML file.
///
/// Values in these structs are SI (metres, radians, kilograms, seconds). The YAML keys carry
/// the file unit (`pitch_mm`, `tilt_deg`); the field lists in scene.cc convert at the boundary
/// and are the single source of the schema (load, save and `traytwin scene --schema`).
///
/// World frame W: origin at the centre of the tray's top surface in the default scene, z up,
/// x along the tray's columns (toward the column index increasing), y along the rows. The
/// tray itself may be moved with `tray.position_mm` and `tray.yaw_deg`.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "common/gripper_shape.h"
#include "common/part_dims.h"
#include "common/units.h"
#include "common/yaml_fields.h"
#include "control/pick_plan.h"
#include "control/scara_model.h"
#include "control/trajectory.h"
#include "perception/grasp.h"
#include "perception/options.h"

namespace traytwin::sim {

/// The charging tray: a block with a rows x cols array of blind round holes.
struct TrayConfig {
  int rows = 8;
  int cols = 8;
  double pitch = 0.024;
  double hole_diameter = 0.014;
  double hole_depth = 0.015;
  double thickness = 0.022;
  double margin = 0.010;
  Eigen::Vector3d color{0.62, 0.64, 0.66};
  /// Centre of the top surface, in W.
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  double yaw = 0.0;
  /// Flat wall segments approximating each round hole for collisions.
  int wall_segments = 24;

  void Fields(yaml::FieldVisitor& v);
};

enum class PartKind { kCylinder, kMesh };

/// The part: a plain cylinder or a mesh from a file. Part frame P: origin at the middle of
/// the central axis, z along the axis toward the top (out of the hole).
struct PartConfig {
  PartKind shape = PartKind::kCylinder;
  double diameter = 2 * PartDims{}.radius;
  double length = PartDims{}.length;
  /// STL or OBJ; the file's z axis is the part's central axis. Relative paths are tried
  /// against the scene file's folder, then the project's assets/ folder.
  std::string mesh;
  /// Metres per mesh file unit (0.001 for files in millimetres).
  double mesh_scale = 0.001;
  double mass = 0.0185;
  double friction = 0.8;
  Eigen::Vector3d color{0.07, 0.07, 0.08};
  double specular = 0.3;

  void Fields(yaml::FieldVisitor& v);
};

/// Which holes hold a part.
struct OccupancyConfig {
  double fill_fraction = 1.0;
  /// When not empty, exactly these holes are filled (fill_fraction must stay 1).
  std::vector<yaml::Cell> filled;
  /// Holes forced empty.
  std::vector<yaml::Cell> empty;
  /// Largest horizontal offset of an upright part from its hole centre.
  double position_jitter = 0.001;

  void Fields(yaml::FieldVisitor& v);
};

/// Parts tilted in their holes. A tilted part sits on a wedge-shaped seat (a burr, chip or
/// deformed floor under one side) that physically holds it at the drawn tilt.
struct TiltConfig {
  double fraction = 0.5;
  double min = 1.0 * kPi / 180.0;
  double max = 12.0 * kPi / 180.0;

  void Fields(yaml::FieldVisitor& v);
};

enum class DepthModel { kIdeal, kD415, kStereo };
/// The name camera.depth_model takes in a scene file.
const char* DepthModelName(DepthModel model);
/// The model of that name (ideal, d415, stereo); nullopt for any other.
std::optional<DepthModel> DepthModelNamed(const std::string& name);

/// Stereo depth noise of an active-IR camera (defaults: Intel RealSense D415).
struct DepthNoiseConfig {
  /// Stereo baseline (D415: 55 mm).
  double baseline = 0.055;
  /// Subpixel disparity error; sigma_z = z^2 * subpixel / (fx * baseline).
  double subpixel_px = 0.08;
  /// Standard deviation of the lateral (in-image) displacement of depth samples.
  double lateral_px = 0.3;
  /// Depth jump between neighbouring pixels that counts as an edge.
  double edge_jump = 0.004;
  /// Probability that a pixel on a depth edge has no depth.
  double edge_dropout = 0.5;
  /// Luminance (0-1) of the colour image below which surfaces return less IR.
  double dark_luminance = 0.2;
  /// Probability of no depth on a black (luminance 0) surface; falls linearly to 0 at
  /// dark_luminance.
  double dark_dropout = 0.3;
  /// Probability of no depth anywhere: the matches a stereo matcher drops on any surface (its
  /// uniqueness and left-right checks).
  double dropout = 0.0;
  /// Side of the square window over which neighbouring samples share their axial noise, as a
  /// matcher's window makes them (1: independent per pixel). Odd.
  int correlation_px = 1;
  /// Mean width by which a nearer surface is widened over a farther one at a depth edge (edge
  /// fattening).
  double fattening_px = 0.0;
  /// Side of the window a matcher finds each pixel's disparity over (1: none). Where the
  /// window's surfaces span less than perception::kBlendSpanPx of disparity, the pixel reads
  /// their weighted mean disparity: a part about as wide as the window is drawn toward what
  /// surrounds it. Odd, at most 21 (the stereo model's largest window).
  int window_px = 1;
  /// How unevenly the window weighs its pixels: the mean spacing of the projected pattern's
  /// dots, whose texture the matcher follows. Log-normal weights give the window as many
  /// effective samples as it holds dots, (window / spacing)^2. 0: even weights.
  double texture_px = 0.0;

  void Fields(yaml::FieldVisitor& v);
};

/// The `stereo` depth model: an active-IR stereo head rendered and matched like a D415's
/// (sim/stereo_depth.h). Positions are along the colour camera's x axis, from the left imager,
/// which is the origin of the depth it computes.
struct StereoConfig {
  /// Left to right imager (D415: 55 mm).
  double baseline = 0.055;
  /// Left imager to the colour camera (D415's factory depth-to-colour extrinsics: about 15 mm).
  double color_offset = 0.015;
  /// Left imager to the pattern projector, which sits between the imagers.
  double projector_offset = 0.035;
  /// Mean spacing of the projected dots in image pixels (angular, so the same at any distance).
  double dot_spacing_px = 6.0;
  /// Standard deviation of a dot's spot in image pixels.
  double dot_sigma_px = 0.7;
  /// Speckle of the laser pattern: the standard deviation of its light over its mean, per pixel
  /// and independent between the imagers (they see the surface from different directions).
  double speckle_contrast = 0.15;
  /// Ambient IR irradiance over the pattern's mean irradiance on a face-on surface at 1 m.
  double ambient_ratio = 0.2;
  /// Full-well capacity and read noise of an imager pixel, electrons; 10-bit readout.
  double full_well_e = 4500;
  double read_noise_e = 2.5;
  /// Auto-exposure: the left image's 99th percentile is put at this fraction of full scale.
  double exposure_level = 0.8;
  /// Matching window side (the D4's census window: 9 px by default).
  int window_px = 9;
  /// Side of the neighbourhood each IR intensity is normalised in before matching, standing for
  /// the census's comparisons of a pixel with its neighbours (see sim/stereo_depth.h).
  int normalise_px = 7;
  /// Disparities the D4 searches (128) and the disparity shift (0: unlimited range).
  int search_px = 128;
  int disparity_shift_px = 0;
  /// A match whose cost is not this many percent below the second best is dropped.
  int uniqueness_percent = 10;

  void Fields(yaml::FieldVisitor& v);
};

/// The RGB-D camera, placed by looking at a point of the tray.
struct CameraConfig {
  int width = 1280;
  int height = 720;
  /// Vertical field of view; fx = fy = (height/2) / tan(fovy/2).
  double fovy = 42.0 * kPi / 180.0;
  /// Distance from the camera to the target point.
  double distance = 1.0;
  /// Angle between the optical axis and the tray normal (0: looking straight down).
  double tilt = 25.0 * kPi / 180.0;
  /// Direction of the camera seen from the target, about the tray z axis (-90: in front,
  /// on the tray's -y side).
  double azimuth = -90.0 * kPi / 180.0;
  double roll = 0.0;
  /// Point looked at, in the tray frame (origin at the top-surface centre).
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
  double znear = 0.3;
  double zfar = 2.0;
  /// Metres per unit of depth.png (RealSense: 1 mm by default, 0.1 mm in high-accuracy use).
  double depth_unit = 0.0001;
  DepthModel depth_model = DepthModel::kD415;
  DepthNoiseConfig noise;
  StereoConfig stereo;

  void Fields(yaml::FieldVisitor& v);
};

/// A 4-DOF SCARA arm like a Yamaha YK400XG: J1 and J2 revolute about z, J3 prismatic along
/// z, J4 the wrist.
/// The arm's geometry and limits are control::ScaraModel's (its defaults a YK400XG's); the
/// scene adds where it is mounted, its parked pose and its rated joint speeds.
struct RobotConfig : control::ScaraModel {
  /// Mounted on the table beside the tray (base_position, in W).
  RobotConfig() { base_position = {-0.25, 0.0, -0.022}; }
  /// Parked pose, out of the camera's way over the tray.
  double park_j1 = 120.0 * kPi / 180.0;
  double park_j2 = 150.0 * kPi / 180.0;
  double park_j4 = 0.0;
  /// Rated joint speeds and accelerations (J3 in m/s and m/s^2).
  control::JointLimits limits;

  void Fields(yaml::FieldVisitor& v);
};

/// Parallel two-finger gripper with box pads: their shape (common/gripper_shape.h, which
/// perception and the pick plan take from here) and how they close.
struct GripperConfig : GripperShape {
  double force = 15.0;
  double friction = 1.0;
  /// Speed of each pad while closing and opening.
  double closing_speed = 0.1;

  void Fields(yaml::FieldVisitor& v);
};

struct PhysicsConfig {
  double timestep = 0.002;
  /// Contact time constant (MuJoCo solref[0]); at least twice the timestep.
  double contact_timeconst = 0.004;
  /// Settling ends when, over a window of settle_hold, every part's mean speed and turning
  /// rate are below these ...
  double settle_speed = 0.001;
  double settle_angular_speed = 1.0 * kPi / 180.0;
  double settle_hold = 0.1;
  /// ... or after settle_max; parts still moving then are reported.
  double settle_max = 3.0;

  void Fields(yaml::FieldVisitor& v);
};

struct LightingConfig {
  double ambient = 0.25;
  double diffuse = 0.6;
  double headlight = 0.25;

  void Fields(yaml::FieldVisitor& v);
};

/// How far the calibration perception is given is off the truth: the camera pose (hand-eye)
/// and the tray's pose (the hole array), each moved by a set distance and turned by a set angle
/// in directions drawn from the seed. The frame is rendered from the true camera; camera.json
/// and tray.json carry the believed poses, gt.json the true ones.
struct CalibrationConfig {
  double camera_position_error = 0;
  double camera_rotation_error = 0;
  double tray_position_error = 0;
  double tray_rotation_error = 0;

  void Fields(yaml::FieldVisitor& v);
};

struct Scene {
  int seed = 1;
  TrayConfig tray;
  PartConfig part;
  OccupancyConfig occupancy;
  TiltConfig tilt;
  CameraConfig camera;
  RobotConfig robot;
  GripperConfig gripper;
  PhysicsConfig physics;
  LightingConfig lighting;
  perception::PerceptionOptions perception;
  control::PickOptions pick;
  CalibrationConfig calibration;

  /// Folder of the scene file, for relative paths (empty: the working directory).
  std::string base_dir;

  void Fields(yaml::FieldVisitor& v);
};

/// Loads, checks and returns a scene. Throws InputError naming file, line, key and the allowed
/// range for unknown keys, wrong types, out-of-range values, values that are wrong together
/// (a tilt the hole cannot hold, a hole the robot cannot reach) and missing mesh files.
Scene LoadScene(const std::string& file);
/// Same for YAML text; `name` stands for the file in messages and `base_dir` for relative paths.
Scene LoadSceneText(const std::string& text, const std::string& name,
                    const std::string& base_dir = "");

/// One changed key: dotted (`tray.hole_diameter_mm`), the value as YAML text in the file's
/// unit ("15", "[0, 0, 900]").
struct SceneOverride {
  std::string key;
  std::string value;
};

/// `file` with `overrides` applied, checked as a whole. Messages name `name` (say "sweep.yaml,
/// cell 3"); a key that is no scene key is refused before anything is loaded.
Scene LoadSceneWithOverrides(const std::string& file, const std::vector<SceneOverride>& overrides,
                             const std::string& name);
/// The same for YAML text; `base_dir` for relative paths.
Scene LoadSceneTextWithOverrides(std::string yaml, const std::vector<SceneOverride>& overrides,
                                 const std::string& name, const std::string& base_dir = "");

/// Every dotted scene key.
std::vector<std::string> SceneKeys();

/// YAML of every field with its meaning as a comment; LoadSceneText of it gives back `scene`.
std::string SaveScene(const Scene& scene);

/// Markdown table of every key, default, unit, range and meaning.
std::string DescribeSceneSchema();

/// The arm's kinematic model as the scene describes it.
control::ScaraModel ScaraModelOf(const Scene& scene);

/// The scene's perception options with the sensor's `auto` values taken from its camera: the
/// d415 model's noise, or no stereo noise under ideal depth.
perception::PerceptionOptions PerceptionOptionsOf(const Scene& scene);

/// The gripper's pads as perception plans grasps with them.
GripperShape GripperShapeOf(const Scene& scene);

/// The checks that need several fields together; `source` gives lines for the messages.
void ValidateScene(const Scene& scene, const yaml::SourceMap& source);

/// A scene built or changed in code, checked as LoadScene checks a file: every field within the
/// range of the schema table (the same field lists), then the checks between fields. Throws
/// InputError naming the dotted key (no file, line 0) and what is allowed. Cell calls it.
void CheckScene(const Scene& scene);

}  // namespace traytwin::sim

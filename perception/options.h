#pragma once
/// Every threshold of the perception pipeline, with its default and meaning. Lengths that
/// depend on the cell are `auto` by default (an empty optional): cell_thresholds.h derives them
/// per hole from the depth sensor's noise at that hole's depth, the pixel footprint there, the
/// part's and the hole's dimensions. A number given in the scene overrides the derivation; the
/// `paper` preset gives every `auto` the fixed value of the paper (Wang et al., "Accurate rapid
/// grasping of small industrial parts from charging tray in clutter scenes") where it gives
/// one, and the value traytwin used for the paper's cell where it does not. Loaded from the
/// `perception:` section of a scene file (keys carry their unit) through the same field lists
/// as the scene.

#include <optional>
#include <string>

#include "common/yaml_fields.h"
#include "perception/tray_localisation_options.h"

namespace traytwin::perception {

enum class DetectorKind { kClassical, kOracle, kOnnx };

/// Which way a part differs from the tray in grey level.
enum class Polarity { kAuto, kDark, kBright };

/// Parts found against the tray by their grey level and their height above it (OpenCV only, no
/// training): the tray's grey level and the noise of its grey and height come from the frame
/// (perception/classical_detector.cc).
struct ClassicalDetectorOptions {
  /// `auto`: the side of the tray's grey level the pixels standing out of the tray lie on;
  /// `dark` or `bright` fixes it.
  Polarity polarity = Polarity::kAuto;
  /// Radius of the morphological opening that removes specks, pixels.
  int open_radius_px = 1;
  /// Connected components smaller than the first multiple of a part's expected image area are
  /// not parts, nor pieces of them (split between the holes they cover) larger than the second.
  double min_area_ratio = 0.2;
  double max_area_ratio = 4.0;
  void Fields(yaml::FieldVisitor& v);
  /// Empty when every field lies within its range (the schema table's); else the first that does
  /// not.
  yaml::FieldError Validate() const;
};

/// Boxes (and masks) from the ground truth, passed through a detector error model.
struct OracleDetectorOptions {
  double miss_rate = 0.0;        ///< probability that a part is not detected
  double false_positives = 0.0;  ///< expected false boxes per frame
  double jitter_px = 1.0;        ///< standard deviation of each box edge
  double scale_error = 0.05;     ///< standard deviation of the relative box size error
  bool masks = true;             ///< hand the ground-truth masks on with the boxes
  void Fields(yaml::FieldVisitor& v);
  /// Empty when every field lies within its range (the schema table's); else the first that does
  /// not.
  yaml::FieldError Validate() const;
};

/// The learned SSD-style detector (onnx_detector.h).
struct OnnxDetectorOptions {
  /// The .onnx file (its description is the .json beside it): as given when absolute, else
  /// in the working folder, else in assets/.
  std::string model = "models/part_ssd.onnx";
  /// The frame is resized to this before the network sees it (multiples of the model's
  /// stride). The committed model was trained at the D415's 1280x720.
  int input_width = 1280;
  int input_height = 720;
  /// Boxes scoring below this are dropped ...
  double score_threshold = 0.5;
  /// ... and of boxes overlapping more than this (IoU) only the best is kept.
  double nms_threshold = 0.3;
  int max_detections = 1000;
  /// Each box is given a mask: its largest connected set of pixels darker than this grey
  /// level (0-1), whose outline the silhouette refinement fits; 0: boxes only.
  double mask_dark_threshold = 0.14;
  void Fields(yaml::FieldVisitor& v);
  /// Empty when every field lies within its range (the schema table's); else the first that does
  /// not.
  yaml::FieldError Validate() const;
};

struct DetectorOptions {
  DetectorKind kind = DetectorKind::kClassical;
  ClassicalDetectorOptions classical;
  OracleDetectorOptions oracle;
  OnnxDetectorOptions onnx;
  void Fields(yaml::FieldVisitor& v);
  /// Empty when every field lies within its range (the schema table's); else the first that does
  /// not.
  yaml::FieldError Validate() const;
};

enum class CropKind { kBoxes, kMask };

/// How a hole's crop is split between the parts in it and near it.
enum class GroupingKind {
  /// Each point goes to a hole whose reachable volume (where its part can be, leaning up to the
  /// hole's limit) holds it within the point's own noise; points two volumes share go to the
  /// part whose first fit explains them better.
  kVolumes,
  /// The paper's region growing on distance from the point nearest the hole's axis.
  kRegionGrowing,
};

struct SegmentationOptions {
  /// Footprint of the virtual box around each hole (paper: 6 cm x 6 cm).
  double virtual_box_size = 0.06;
  /// The virtual box reaches this far above the highest point a part can have.
  double virtual_box_margin = 0.003;
  bool use_virtual_boxes = true;
  bool use_detected_boxes = true;
  /// `boxes`: union of virtual and detected boxes, then region growing; `mask`: the detector's
  /// mask where it gives one (boxes otherwise).
  CropKind crop = CropKind::kBoxes;
  GroupingKind grouping = GroupingKind::kVolumes;
  /// Points less than this above the tray's top surface are the tray (auto: three standard
  /// deviations of the tray surface's height noise at the hole; paper preset 3 mm).
  std::optional<double> surface_clearance;
  /// Region growing joins neighbouring pixels whose points are closer than this (auto: a
  /// neighbourhood's span and three standard deviations of the difference of two samples'
  /// depth noise; paper preset 3 mm).
  std::optional<double> grow_distance;
  /// Pixel radius of the neighbourhood region growing looks at (bridges missing depth).
  int grow_radius_px = 2;
  /// Fewer points than `min_found_points` in a hole are noise, not a part (auto: more than the
  /// tray's noise puts into an empty hole's volume once in 10,000 holes; paper preset 8); a
  /// part needs `min_points` for a fit (auto: the pose's five free parameters and three to
  /// test the fit; paper preset 25).
  std::optional<int> min_found_points;
  std::optional<int> min_points;
  void Fields(yaml::FieldVisitor& v);
  /// Empty when every field lies within its range (the schema table's); else the first that does
  /// not.
  yaml::FieldError Validate() const;
};

enum class InitKind { kPaper, kPca, kMultiStart };

struct CoarsePoseOptions {
  /// RANSAC inlier distances of the axis line (paper: 4 mm) and of the plane parallel to it
  /// (paper: 2 mm). Auto: the paper's values as fractions of the part's radius (0.8 and 0.4 of
  /// the paper's 5 mm), with two standard deviations of the depth noise added in quadrature.
  std::optional<double> line_inlier;
  std::optional<double> plane_inlier;
  int ransac_iterations = 200;
  /// `paper`: the paper's frame (Z' the plane normal, Y' = Z' x axis, X' = Y' x Z'); `pca`:
  /// axis from the segment's principal direction; `multi_start`: the paper's frame turned about
  /// the axis `starts` times, the ICP result with the lowest RMSE kept.
  InitKind init = InitKind::kPaper;
  int starts = 6;
  /// Move the origin from the centroid of the seen surface to where the part's centre must be
  /// for that surface (a circle of the part's radius about the axis, the top at the highest
  /// points). The paper's origin at the centroid lies about 0.6 radius in front of the axis and
  /// half the part's length too high, outside ICP's 2 mm correspondence distance.
  bool centre_origin = true;
  /// With centre_origin: also refine the line's direction by a cylinder of the part's radius
  /// fitted to the side points.
  bool fit_cylinder = true;
  /// Also start ICP with the axis along the tray's normal, and keep the better fit.
  bool tray_normal_start = true;
  void Fields(yaml::FieldVisitor& v);
  /// Empty when every field lies within its range (the schema table's); else the first that does
  /// not.
  yaml::FieldError Validate() const;
};

enum class IcpKind { kPointToPoint, kPointToPlane };

struct IcpOptions {
  IcpKind variant = IcpKind::kPointToPlane;
  /// The paper's four stop rules, read as PCL (which the paper's settings name) applies them
  /// to clouds in millimetres: 20 iterations; a step smaller than 1e-6 (rotation in radians
  /// plus translation in millimetres, so 1 nanometre-scale: 1e-9 m + rad); a change of the mean
  /// squared correspondence distance under 0.1 mm^2; correspondences within 2 mm. Auto: the
  /// step under a thousandth of a pixel's footprint; the mean squared error changing by less
  /// than 5 % of the depth noise's variance (the paper's 0.1 mm^2 against its D415's
  /// 1.5 mm at 1 m); correspondences within three standard deviations of the noise.
  int max_iterations = 20;
  std::optional<double> transformation_epsilon;
  std::optional<double> mse_change;
  std::optional<double> max_correspondence;
  /// Points sampled uniformly over the part's surface for the model cloud (the second paper
  /// used 38,046).
  int model_points = 4000;
  /// A part given as a cylinder is matched against its exact surface rather than the cloud
  /// sampled from it (no gaps between samples; a closed form instead of a tree search). Mesh
  /// parts always use their cloud.
  bool exact_surface = true;
  /// The part's bottom rests on its hole's floor, within the play between part and hole: add
  /// that as a prior to the point-to-plane error (standard deviation: half the play). A few
  /// dozen noisy depth points leave the axis direction uncertain by several degrees; the prior
  /// bounds it by the hole.
  bool hole_prior = true;
  /// Weight point-to-plane residuals by the depth sensor's noise along each normal (the
  /// `sensor:` model at each point's depth).
  bool sensor_weights = true;
  /// Across the line of sight a depth point is good to about a pixel: stereo matching blurs
  /// depth edges over its window, so points at a part's outline may carry the next pixel's depth.
  double lateral_sigma_px = 1.0;
  void Fields(yaml::FieldVisitor& v);
  /// Empty when every field lies within its range (the schema table's); else the first that does
  /// not.
  yaml::FieldError Validate() const;
};

/// After ICP, the pose is refined with the detector's mask outline where it gives one (see
/// silhouette.h).
struct RefineOptions {
  bool silhouette = true;
  /// How far (pixels, standard deviation) a mask's outline strays from the true one.
  double outline_sigma_px = 0.5;
  int iterations = 8;
  /// Refine from upright over the hole's floor as well as from ICP's pose, keeping the lower
  /// cost (outline, depth and priors together).
  bool upright_start = true;
  /// Pose a part the detector shows where the depth has too few samples of it by its outline
  /// and the hole alone, when the outline fits within its noise.
  bool outline_only = true;
  void Fields(yaml::FieldVisitor& v);
  /// Empty when every field lies within its range (the schema table's); else the first that does
  /// not.
  yaml::FieldError Validate() const;
};

struct GraspOptions {
  /// The grasp point lies on the axis this far below the part's top.
  double depth_below_top = 0.006;
  /// Room each jaw needs beyond the part at the grasp (auto: three standard deviations of the
  /// pose's uncertainty along the closing direction, and the pads' 0.15 mm landing tolerance;
  /// paper preset 1 mm).
  std::optional<double> clearance;
  /// Closing directions searched over the half circle for the one that keeps the pads
  /// clearest of the neighbours (grasp.h); 0: the rule's alone (across the lean, or along the
  /// tray's diagonal when upright), never checked against the neighbours.
  int yaw_candidates = 36;
  /// Grasp heights tried, deepest first: from depth_below_top up to min_depth_below_top in
  /// even steps. A higher grasp's pads start higher, so they sweep less of what stands
  /// around the part's foot; the deepest height at which a closing direction keeps clear wins.
  /// 1: depth_below_top alone.
  int height_candidates = 4;
  /// The highest grasp: at 0 the grasp point is at the part's top and the pads cover half their
  /// height of it.
  double min_depth_below_top = 0;
  void Fields(yaml::FieldVisitor& v);
  /// Empty when every field lies within its range (the schema table's); else the first that does
  /// not.
  yaml::FieldError Validate() const;
};

struct AcceptanceOptions {
  /// A fit is trusted when the RMS distance of its correspondences is below this (auto: twice
  /// the RMS the depth noise gives at the hole; paper preset 2.5 mm) ...
  std::optional<double> max_rmse;
  /// ... and at least this fraction of the segment's points found a model point.
  double min_inlier_fraction = 0.6;
  /// A fit whose part's bottom lies farther than this outside its hole's floor (beyond the
  /// play, above or below the floor) has diverged (auto: three standard deviations of where the
  /// bottom can be, the hole prior's spread and a sample's lateral noise; paper preset 3 mm).
  std::optional<double> max_bottom_offset;
  void Fields(yaml::FieldVisitor& v);
  /// Empty when every field lies within its range (the schema table's); else the first that does
  /// not.
  yaml::FieldError Validate() const;
};

/// The depth sensor's noise (sensor_noise.h). Auto: the scene's camera (its `camera.noise`
/// under the d415 model; quantisation alone under ideal depth), so a twin's perception knows its
/// sensor as a real cell's would from the camera's data sheet or a measured plane.
struct SensorOptions {
  std::optional<double> baseline;
  std::optional<double> subpixel_px;
  std::optional<double> lateral_px;
  std::optional<double> correlation_px;
  std::optional<double> window_px;
  void Fields(yaml::FieldVisitor& v);
  /// Empty when every field lies within its range (the schema table's); else the first that does
  /// not.
  yaml::FieldError Validate() const;
};

/// Which calibration places what the frame shows in the world (the robot's frame). The frame
/// gives the tray relative to the camera; the world pose of one of the two must be trusted.
enum class TrayReference {
  /// The tray's pose as given (tray.json: the hole array measured in the robot's frame before
  /// the run, as the paper's cell does): the camera's pose is corrected from the frame, so a
  /// hand-eye calibration error is absorbed.
  kTray,
  /// The camera's pose as given (camera.json, the hand-eye calibration): the tray's is
  /// measured in every frame, so a tray placed off its taught pose is absorbed.
  kCamera,
};

/// The tray found in every frame (tray_localisation.h) before anything else: the virtual
/// boxes, the hole prior and the grasps follow where the frame shows it.
struct TrayOptions {
  bool localise = true;
  TrayReference reference = TrayReference::kTray;
  TrayLocalisationOptions localisation;
  void Fields(yaml::FieldVisitor& v);
  /// Empty when every field lies within its range and the localisation's fractions are
  /// consistent (TrayLocalisationOptions::Validate); else the first field that is not.
  yaml::FieldError Validate() const;
};

/// Which values the thresholds left `auto` take.
enum class ThresholdPreset {
  kAuto,   ///< derived per hole from the cell (cell_thresholds.h)
  kPaper,  ///< the paper's fixed numbers, as traytwin used them for the paper's cell
};

struct PerceptionOptions {
  ThresholdPreset thresholds = ThresholdPreset::kAuto;
  SensorOptions sensor;
  TrayOptions tray;
  DetectorOptions detector;
  SegmentationOptions segmentation;
  CoarsePoseOptions coarse;
  IcpOptions icp;
  RefineOptions refine;
  GraspOptions grasp;
  AcceptanceOptions acceptance;
  void Fields(yaml::FieldVisitor& v);
  /// Empty when every field lies within its range (the schema table's), `sensor.window_px` is
  /// odd and the tray's options are consistent; else the first field that is not, its key
  /// relative to the `perception:` section. The scene's loader and the Pipeline call it.
  yaml::FieldError Validate() const;
};

}  // namespace traytwin::perception

#pragma once
/// Thresholds derived from the cell, per hole. A threshold that fits a 1 cm part 1 m from a
/// D415 (the paper's 2 mm correspondences, 3 mm region growing) is below the depth noise at
/// 1.5 m and above the whole part at 0.5 m, so every length threshold left `auto` in the
/// options is computed here from what the cell is: the depth sensor's noise at the depth of the
/// hole, the pixel footprint there, the angle the camera sees the tray at, the part's and the
/// hole's dimensions. A number given in the options is used as it is; the `paper` preset gives
/// every `auto` the paper's fixed number. Each rule is documented on its field and in the
/// README ("Thresholds from the cell").

#include <vector>

#include "perception/camera.h"
#include "perception/coarse_pose.h"
#include "perception/options.h"
#include "perception/sensor_noise.h"
#include "perception/tray_prior.h"

namespace traytwin::perception {

/// How many standard deviations of noise every auto threshold admits (0.27 % of a Gaussian's
/// samples fall outside).
inline constexpr double kNoiseSigmas = 3.0;
/// The probability per hole that the tray's noise alone makes an empty hole look occupied,
/// which `min_found_points` keeps under.
inline constexpr double kEmptyHoleFalseRate = 1e-4;
/// Unknowns of a part's pose once its bottom rests in its hole: lean (2), position (3, the
/// hole prior bounding two of them); rotation about a round part's axis is not observable.
inline constexpr int kPoseUnknowns = 5;

/// What perception knows of the cell: the camera, the tray (as localised), the part, the
/// largest lean a hole allows, the sensor's noise and the model cloud's point spacing.
struct CellModel {
  CameraInfo camera;
  TrayPrior tray;
  PartDims part;
  double max_lean = 0;
  DepthNoise noise;
  /// Mean distance between neighbouring model cloud points, metres.
  double model_spacing = 0;
  /// Standard deviation of the tray's top plane as perception knows it (0: calibration
  /// trusted), metres; it adds to the height noise of the tray's samples.
  double tray_plane_sigma = 0;
};

/// The cell as seen at one hole, and the thresholds in force there.
struct HoleThresholds {
  // the cell at the hole
  double depth = 0;      ///< planar depth of the middle of the part's exposed length, m
  double range = 0;      ///< distance from the camera to it, m
  double view_cos = 1;   ///< cosine of the angle between the line of sight and the tray's normal
  double sigma_z = 0;    ///< the sensor's planar depth noise there (standard deviation)
  double sigma_ray = 0;  ///< the same along the line of sight
  double sigma_lateral = 0;     ///< a sample's position noise across the line of sight
  double sigma_height = 0;      ///< height noise of a sample of the tray's top surface
  double sigma_horizontal = 0;  ///< a sample's position noise along the tray's top surface
  double footprint = 0;         ///< what one pixel spans there, m
  double expected_points = 0;   ///< pixels the part covers above the clearance (before dropout)
  double prior_sigma = 0;  ///< spread of the part's bottom about the hole's centre (half the play)
  double prior_vertical_sigma = 0;  ///< ... and up and down: a leaning part's bottom centre lifts
  // the thresholds (each an option's value, or derived)
  double surface_clearance = 0;
  double grow_distance = 0;
  double line_inlier = 0;
  double plane_inlier = 0;
  double max_correspondence = 0;
  double mse_change = 0;
  double transformation_epsilon = 0;
  double max_rmse = 0;
  double max_bottom_offset = 0;
  int min_found_points = 0;
  int min_points = 0;
  /// Expected count of tray samples that pass the clearance inside an empty hole's volume.
  double false_points = 0;
};

/// How deep a pad may clip a part while landing and still shove it aside rather than land on it
/// (the geometric scorer's rule, sim/geometric_scorer.h).
inline constexpr double kPadLandingTolerance = 1.5e-4;

/// The room each jaw needs beyond the part at the grasp: the option's, the paper preset's 1 mm,
/// or three standard deviations of the pose along the closing direction (`sigma_closing`) and
/// the pads' landing tolerance.
double JawClearance(const PerceptionOptions& options, double sigma_closing);
/// Whether JawClearance derives it from the pose (neither given nor the paper preset's).
bool JawClearanceIsDerived(const PerceptionOptions& options);

/// The thresholds of hole `h` (index into cell.tray.holes).
HoleThresholds ResolveHoleThresholds(const PerceptionOptions& options, const CellModel& cell,
                                     size_t h);

/// The thresholds at the centre of the tray (poses.json's frame-level `thresholds`).
HoleThresholds ResolveTrayCentreThresholds(const PerceptionOptions& options, const CellModel& cell);

/// The smallest n with P(N >= n) <= `rate` for N ~ Poisson(`lambda`), and at least `floor`.
int PoissonThreshold(double lambda, double rate, int floor);

/// The sensor's noise: the options' values, the `fallback` (the scene's camera) where auto,
/// and the frame's depth unit.
DepthNoise ResolveSensor(const SensorOptions& options, const DepthNoise& fallback,
                         double depth_unit);

}  // namespace traytwin::perception

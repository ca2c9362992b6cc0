#pragma once
/// The tray's pose found in one RGB-D frame, for a cell whose calibration (the camera's pose
/// and the tray's, `camera.json` and `tray.json`) may be off by millimetres and a degree.
///
/// At 1 m a 0.5 deg error of the camera's pose moves every hole about 9 mm in the frame; a hole
/// is 14 mm across. The tray is found relative to the camera (X_CT), so an error of either
/// pose is corrected alike:
///  1. the top face's plane from the depth points near the given tray (RANSAC, then noise-
///     weighted least squares): the tray's tilt and its distance along its normal;
///  2. the in-plane position and yaw, coarsely: the points on the top face and those below it,
///     folded modulo the pitch, place the hole grid to a few millimetres whatever its offset;
///     the outline fixes which multiple of the pitch;
///  3. the whole pose, precisely: robust Gauss-Newton over the depth points that see the top
///     face (their depth against the face's along each line of sight) and the edges found along
///     the predicted hole rims and outline: in the colour image where it shows them, in the depth
///     image where a rim borders a hole's floor (lit as the face); a rim's far side, which a
///     part in the hole may hide, is left out, and so is a sample whose far side is nearer than
///     the face (a part or the arm standing over it).
/// The pose is reported in the world of the frame's camera pose as given (X_WC_given * X_CT),
/// the frame in which perception places everything it sees.
///
/// Pure: no MuJoCo, no file access; the same frame gives the same result.

#include <Eigen/Geometry>
#include <cmath>
#include <string>

#include "perception/frame.h"
#include "perception/sensor_noise.h"
#include "perception/tray_localisation_options.h"
#include "perception/tray_prior.h"

namespace traytwin::perception {

struct TrayLocalisation {
  bool ok = false;
  /// Why the tray was not found (empty when ok), with the figures that decided it.
  std::string reason;
  /// The tray's top-surface centre, z up, in the world of the frame's camera pose as given
  /// (X_WC_given * X_CT found). The given X_WT when not ok.
  Eigen::Isometry3d X_WT = Eigen::Isometry3d::Identity();
  /// Covariance of the found pose as a perturbation in the tray frame (X_WT * exp(d), d =
  /// rotation in radians, then translation in metres), from the final least-squares system
  /// with each kind of residual scaled by its own spread.
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();
  /// 1-sigma of the largest direction of the translation (metres) and of the rotation (radians).
  double position_sigma = 0, rotation_sigma = 0;
  /// Found against given X_WT: the move of the origin (world frame, metres) and the angle of
  /// the turn between the two (radians).
  Eigen::Vector3d correction_translation = Eigen::Vector3d::Zero();
  double correction_angle = 0;
  /// Depth points on the top face in the final fit, and their RMS depth off it along their
  /// lines of sight (metres).
  int plane_points = 0;
  double plane_rms = 0;
  /// Edge samples in the final fit (rims from either image, outline), and the colour image's
  /// samples' RMS distance from the predicted edges (pixels).
  int rim_points = 0, outline_points = 0;
  double edge_rms_px = 0;
  /// Wall time of the call.
  double milliseconds = 0;
};

/// The tray of `given` found in `frame` (whose camera pose is the given one, as camera.json
/// has it). `noise` is the depth sensor's. Requires rgb CV_8UC3 and depth CV_16UC1 of the
/// camera's size, a prior with rows, cols, pitch and hole_diameter, and valid `options`
/// (their Validate; std::invalid_argument otherwise); throws std::logic_error where the frame or
/// the prior is not so. Every other failure is a result with ok false and a reason, never a NaN
/// pose.
TrayLocalisation LocaliseTray(const Frame& frame, const TrayPrior& given, const DepthNoise& noise,
                              const TrayLocalisationOptions& options = {});

/// The share of the top face of `tray` (the outline as its margin gives it) that lies farther
/// than `reach` (metres) from every hole's rim and from the outline: at most what the precise fit
/// takes of the face's depth points when a sample's place in the image is known to `reach`.
/// Sampled a 64th of the pitch apart (at most 1024 samples along the longer side).
double TopFaceShareClear(const TrayPrior& tray, double reach);

/// `given` moved to the tray found: X_WT and every hole's top-edge centre (unchanged when the
/// tray was not found).
TrayPrior RelocatedTray(const TrayPrior& given, const TrayLocalisation& found);

}  // namespace traytwin::perception

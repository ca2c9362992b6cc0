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

#include <cmath>
#include <string>

#include <Eigen/Geometry>

#include "common/yaml_fields.h"
#include "perception/frame.h"
#include "perception/sensor_noise.h"
#include "perception/tray_prior.h"

namespace traytwin::perception {

struct TrayLocalisationOptions {
  /// How far each of the two given poses (the camera's, the tray's) may be off its true one:
  /// moved by up to `max_position_error` and turned by up to `max_rotation_error`. The search
  /// covers both at once: every point of the tray may be off by the sum of both moves, both
  /// turns times their lever (the camera's distance, the tray's half diagonal). Defaults: 5 mm
  /// and 1 deg, beyond the 3 mm and 0.5 deg of calibration error the cell is specified for.
  double max_position_error = 0.005;
  double max_rotation_error = 1.0 * M_PI / 180;
  /// A depth point lies on the top face when it is within this many standard deviations of
  /// the sensor's noise at its depth (along the face's normal), and a sample in the image is
  /// hidden when the depth beyond it is nearer than the face by as much. 3: 0.3 % of true
  /// points are lost.
  double inlier_sigmas = 3.0;
  /// Tukey's biweight, in robust standard deviations of each kind of residual: 4.685 keeps
  /// 95 % efficiency on Gaussian errors and gives no weight to farther outliers.
  double tukey_constant = 4.685;
  /// RANSAC stops when a sample of three top-face points has been drawn with this probability,
  /// at the top face's share of the points searched (its area over the searched area, halved
  /// for what the parts hide).
  double ransac_confidence = 0.999;
  /// At most this many depth points for the precise fit (a regular subset of pixels beyond it),
  /// a quarter of them for the coarse steps: every pixel of the default tray at 1 m, whose top
  /// face's tilt is then known to sensor sigma / (sqrt(n) x tray size), 0.01 deg.
  int max_points = 80000;
  /// Edge samples are this far apart along each predicted rim and outline, pixels: 2, so that
  /// no two read the same pixels on either side of their edge and their errors are independent.
  double edge_spacing_px = 2.0;
  /// ... and wider where the rims and the outline would give more samples than this (a near
  /// camera): 2,000 place the tray to a few hundredths of a pixel, below what the pixel
  /// staircase of the edges leaves; the default tray at 1 m gives about 1,700.
  int max_edge_samples = 2000;
  /// A pixel shows the top face when its grey level is within this many robust standard
  /// deviations of the grey levels of the top face's pixels (never closer than one grey level).
  double grey_sigmas = 4.0;
  /// Rounds of the precise fit at most: each searches the edges afresh around the pose so far,
  /// then takes Gauss-Newton steps on them until a step moves no point of the tray by more than
  /// `step_tolerance_px` in the image. Rounds end once a round has moved the tray less than a
  /// tenth of a pixel (the same edges would be found again), with one more on every depth point.
  int iterations = 8;
  double step_tolerance_px = 0.01;
  /// Refusals, each as a share of what the tray should show: the part of the top face inside the
  /// image; the depth points on the face's plane (and later in the fit) of those the face would
  /// give with nothing in front of it and no dropout, which the dropout, the bands kept off the
  /// rims and what the parts hide bring down; the rim and outline samples that found their edge
  /// (about 60 % do on the default cell).
  double min_visible_fraction = 0.5;
  double min_plane_fraction = 0.25;
  double min_edge_fraction = 0.1;
  /// The outline must tell the hole grid's position from its neighbours one pitch away: the
  /// runner-up must score lower than the best by at least this share of what a shift by one
  /// pitch costs with the whole outline in view (the score counts top-face points inside the
  /// outline less those outside it, so a shift costs twice the points of a row or column of
  /// cells; with one side of the outline out of view, half of that).
  double min_outline_contrast = 0.25;

  void Fields(yaml::FieldVisitor& v);
};

/// Empty when `options` can be used, else a message naming the first bad field and its value.
std::string ValidateOptions(const TrayLocalisationOptions& options);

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
/// (ValidateOptions); throws std::logic_error otherwise. Every other failure is a result with
/// ok false and a reason, never a NaN pose.
TrayLocalisation LocaliseTray(const Frame& frame, const TrayPrior& given, const DepthNoise& noise,
                              const TrayLocalisationOptions& options = {});

/// `given` moved to the tray found: X_WT and every hole's top-edge centre (unchanged when the
/// tray was not found).
TrayPrior RelocatedTray(const TrayPrior& given, const TrayLocalisation& found);

}  // namespace traytwin::perception

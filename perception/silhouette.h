#pragma once
/// Refinement of a part's pose by its silhouette in the image together with its depth points.
///
/// A 1 cm part 1 m from a D415 gives a few dozen depth points with 1.5 mm of noise along the
/// line of sight: enough to place its top within a millimetre, not to tell its lean to better
/// than several degrees. Its outline in the image, which the detector's mask gives, is precise
/// to a pixel. This stage moves the pose (Gauss-Newton on numeric derivatives) to make the
/// predicted outline of the part (the convex hull of its top rim and of its side down to where
/// the tray hides it) meet the mask's outline, while the depth points stay on the
/// model (noise-weighted point-to-plane) and the bottom stays over the hole.

#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <vector>

#include "perception/camera.h"
#include "perception/coarse_pose.h"
#include "perception/icp.h"

namespace traytwin::perception {

/// The part's outline as the detector saw it.
struct SilhouetteObservation {
  std::vector<cv::Point2f> contour;  ///< outer boundary pixels, image coordinates
  cv::Rect roi;                      ///< the mask's box, padded
  bool ok = false;
};

/// `mask`: CV_8UC1 over `box` (non-zero: part).
SilhouetteObservation ObserveSilhouette(const cv::Mat& mask, const cv::Rect& box);

/// Whether one pose of a part fits its outline of `contour_px` pixels (RMS `rms_px`) worse than
/// another does (`rms_best_px`) by more than the outline's noise `sigma_px` allows. The sum of
/// squares rises by N (rms^2 - rms_best^2); in units of the outline's variance, and per
/// kOutlineCorrelationPx pixels that share one error (an edge's staircase and blur), it follows
/// a chi-square of the pose's 6 degrees of freedom where the two poses differ by noise alone:
/// past that distribution's 3 sigma quantile they differ by more.
bool OutlineFitsWorse(size_t contour_px, double rms_px, double rms_best_px, double sigma_px);

/// The predicted outline (image coordinates, convex hull) of the part at X_WP in the hole
/// centred at `hole_W` (on the tray's top surface through X_WT, z up): what of the part shows
/// above the tray and, through the play, below its surface.
std::vector<cv::Point2f> PredictSilhouette(const Eigen::Isometry3d& X_WP, const PartDims& part,
                                           const CameraInfo& camera, const Eigen::Isometry3d& X_WT,
                                           const Eigen::Vector3d& hole_W, double hole_radius);

struct SilhouetteRefinement {
  Eigen::Isometry3d X_WP = Eigen::Isometry3d::Identity();
  double outline_rms_px = 0;  ///< RMS distance between the outlines at the end
  int iterations = 0;
  /// The robust cost at the end (squared standard deviations): the outline's, the depth
  /// samples' (one that finds no model point within the gate counts as lying at it) and the
  /// priors'. Refinements of one part from different starts compare by it.
  double cost = INFINITY;
  /// Of the pose at the end, from the Gauss-Newton system of the outline, depth and prior
  /// residuals (each in standard deviations), scaled up when they exceed their noise.
  PoseCovariance covariance = PoseCovariance::Zero();
};

struct SilhouetteInputs {
  const PartDims& part;
  const CameraInfo& camera;
  const Eigen::Isometry3d& X_WT;
  Eigen::Vector3d hole_W;  ///< centre of the hole's top edge
  double hole_radius;
  const SilhouetteObservation& observed;
  const ModelIndex& model;
  const std::vector<Eigen::Vector3d>& points_W;
  const IcpSensor& sensor;
  const IcpAnchor* anchor;        ///< may be null
  double max_correspondence;      ///< for the depth points
  double outline_sigma_px = 0.5;  ///< how far a true outline pixel strays
};

SilhouetteRefinement RefineWithSilhouette(const Eigen::Isometry3d& X_WP_start,
                                          const SilhouetteInputs& in, int iterations = 6);

}  // namespace traytwin::perception

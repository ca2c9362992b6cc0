#pragma once
/// Iterative closest point: the part's model cloud moved onto a segment of the scene, with the
/// paper's four stop rules (iterations, change of the transform, change of the RMS error, and
/// the largest correspondence distance) and point-to-point or point-to-plane errors.
///
/// Correspondences are searched in the model frame, so the model's k-d tree is built once and
/// serves every part of a frame. For a symmetric part the rotation about its axis is not
/// observable; point-to-plane damps that direction instead of letting it drift.

#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "perception/kd_tree.h"
#include "perception/model_cloud.h"
#include "perception/options.h"

namespace traytwin::perception {

/// The model cloud and its search tree, built once.
struct ModelIndex {
  explicit ModelIndex(ModelCloud cloud) : model(std::move(cloud)), tree(model.points) {}
  ModelCloud model;
  KdTree3 tree;
};

struct IcpResult {
  Eigen::Isometry3d X_WP = Eigen::Isometry3d::Identity();  ///< model (part) frame in the world
  double rmse = 0;             ///< over the correspondences of the last iteration, metres
  double inlier_fraction = 0;  ///< scene points with a model point within max_correspondence
  int iterations = 0;
  /// Which rule stopped it: "iterations", "transformation", "mse", or "no correspondences".
  std::string stop_rule;
};

/// Prior knowledge of where a point of the part must be: `p_P` (part frame) near `target_W`,
/// with standard deviation `sigma` in the horizontal plane of `up_W` and `vertical_sigma` along
/// it. It enters the point-to-plane error as extra residuals weighing like 1 / sigma^2 against
/// the points' noise. For a part in a hole: its bottom over the hole's floor. The vertical term
/// keeps ICP from sliding the symmetric model along its axis, where only the few points of the
/// top face hold it.
struct IcpAnchor {
  Eigen::Vector3d p_P = Eigen::Vector3d::Zero();
  Eigen::Vector3d target_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d up_W = Eigen::Vector3d::UnitZ();
  double sigma = 0.001;
  double vertical_sigma = 0.0015;

  /// The anchor's residuals at pose X_WP, in standard deviations: two horizontal, one vertical.
  Eigen::Vector3d Residuals(const Eigen::Isometry3d& X_WP) const;
};

/// The depth sensor's noise, for weighting point-to-plane residuals by their variance along
/// the model's normal: the stereo depth error (growing with z^2) along the line of sight,
/// the pixel-sized lateral error across it. Points seen edge-on (the part's silhouette) then
/// count for what they are worth: their depth error hardly moves them along the normal.
struct IcpSensor {
  Eigen::Vector3d camera_W = Eigen::Vector3d::Zero();
  double fx = 1000;
  double depth_sigma_1m = 1.55e-3;  ///< depth standard deviation at 1 m
  double lateral_sigma_px = 0.5;

  /// Variance of the error of a depth point at p_W along the unit normal n_W.
  double NormalVariance(const Eigen::Vector3d& p_W, const Eigen::Vector3d& n_W) const;
};

IcpResult AlignModel(const ModelIndex& model, const std::vector<Eigen::Vector3d>& scene_W,
                     const Eigen::Isometry3d& X_WP_start, const IcpOptions& options,
                     const IcpAnchor* anchor = nullptr, const IcpSensor* sensor = nullptr);

/// RMS distance and inlier fraction of `scene_W` against the model at X_WP.
void ScoreAlignment(const ModelIndex& model, const std::vector<Eigen::Vector3d>& scene_W,
                    const Eigen::Isometry3d& X_WP, double max_correspondence, double* rmse,
                    double* inlier_fraction);

}  // namespace traytwin::perception

#pragma once
/// Iterative closest point: the part's model cloud moved onto a segment of the scene, with the
/// paper's four stop rules (iterations, change of the transform, change of the RMS error, and
/// the largest correspondence distance) and point-to-point or point-to-plane errors.
///
/// Correspondences are searched in the model frame, so the model's k-d tree is built once and
/// serves every part of a frame. For a symmetric part the rotation about its axis is not
/// observable; point-to-plane damps that direction instead of letting it drift.

#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "perception/cell_thresholds.h"
#include "perception/kd_tree.h"
#include "perception/model_cloud.h"
#include "perception/options.h"
#include "perception/sensor_noise.h"
#include "perception/window_blend.h"

namespace traytwin::perception {

/// A point of the model's surface (part frame): where it is, its outward normal, and the
/// direction it curves in times its curvature (zero where flat).
struct SurfacePoint {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d bend = Eigen::Vector3d::Zero();
};

/// The model to match against, built once: its cloud and search tree, and for a round part
/// given as a cylinder its exact surface (`cylinder`), which matching then uses instead of the
/// cloud (no sampling gaps, and a closed form instead of a tree search).
struct ModelIndex {
  explicit ModelIndex(ModelCloud cloud, std::optional<PartDims> exact = std::nullopt)
      : model(std::move(cloud)), tree(model.points), cylinder(exact) {}
  ModelCloud model;
  KdTree3 tree;
  std::optional<PartDims> cylinder;

  /// The surface point nearest `q_P` (part frame) no farther than sqrt(max_dist2): false when
  /// none. `hint` (may be null) is the cloud point the query last found, and is updated.
  bool Nearest(const Eigen::Vector3d& q_P, double max_dist2, int* hint, SurfacePoint* out,
               double* dist2) const;
};

/// The rules one alignment runs with: the options' variant and iterations, the hole's
/// thresholds for the rest.
struct IcpRules {
  IcpKind variant = IcpKind::kPointToPlane;
  int max_iterations = 20;
  double transformation_epsilon = 1e-9;
  double mse_change = 1e-7;
  double max_correspondence = 0.002;
};
IcpRules RulesOf(const IcpOptions& options, const HoleThresholds& thresholds);

/// Which of the paper's rules stopped ICP.
enum class IcpStop { kIterations, kTransformation, kMse, kNoCorrespondences };
const char* IcpStopName(IcpStop stop);

/// 6x6 covariance of a pose's error as a small motion about the part's origin in the world:
/// (rotation vector, translation), radians and metres.
using PoseCovariance = Eigen::Matrix<double, 6, 6>;

struct IcpResult {
  Eigen::Isometry3d X_WP = Eigen::Isometry3d::Identity();  ///< model (part) frame in the world
  double rmse = 0;             ///< over the correspondences of the last iteration, metres
  double inlier_fraction = 0;  ///< scene points with a model point within max_correspondence
  int iterations = 0;
  IcpStop stop_rule = IcpStop::kIterations;
  /// From the point-to-plane normal equations at the end (noise-weighted residuals and the
  /// hole prior), scaled up when the residuals exceed the noise; zero for point-to-point.
  PoseCovariance covariance = PoseCovariance::Zero();
  /// The shift of the samples along their lines of sight (away from the camera positive) that
  /// the fit found they share (IcpSensor::shared_sigma; 0 without it).
  double ray_shift = 0;
};

/// `scene_W` moved by `shift` along each sample's line of sight from `camera_W`.
std::vector<Eigen::Vector3d> ShiftAlongRays(const std::vector<Eigen::Vector3d>& scene_W,
                                            const Eigen::Vector3d& camera_W, double shift);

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
  /// The part's axis leans from `up_W` by at most `max_lean` (the hole's walls stop it); past
  /// it, each `lean_sigma` counts as one standard deviation.
  double max_lean = M_PI;
  double lean_sigma = 0.02;

  /// The anchor's residuals at pose X_WP, in standard deviations: two horizontal, one vertical.
  Eigen::Vector3d Residuals(const Eigen::Isometry3d& X_WP) const;
  /// How far past max_lean the axis of X_WP leans, in standard deviations (0 within it).
  double LeanResidual(const Eigen::Isometry3d& X_WP) const;
};

/// The depth sensor's noise, for weighting point-to-plane residuals by their variance along
/// the model's normal: the stereo depth error (growing with z^2) along the line of sight,
/// the pixel-sized lateral error across it. Points seen edge-on (the part's silhouette) then
/// count for what they are worth: their depth error hardly moves them along the normal.
struct IcpSensor {
  Eigen::Vector3d camera_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d optical_axis_W = Eigen::Vector3d::UnitZ();  ///< planar depth is along it
  double fx = 1000;
  DepthNoise noise;
  double lateral_sigma_px = 0.5;
  /// The tray's top (its normal, and up . p of its points) and the clearance above it that
  /// segmentation kept samples by (0: none).
  Eigen::Vector3d up_W = Eigen::Vector3d::UnitZ();
  double top_height = 0;
  double clearance = 0;
  /// Standard deviation of a depth error the part's samples share along their lines of sight
  /// (a matcher's window spans the part: DepthNoise::SharedShare of a sample's). Above 0, the fit
  /// estimates that common shift with the pose, the shift's prior of this spread against the
  /// hole prior, so the shared error moves the samples rather than the part.
  double shared_sigma = 0;
  /// The matcher's window over the part (window_blend.h), or null: with it each sample is
  /// compared where the window puts the surface its pixel sees, not on the surface.
  const WindowBlend* blend = nullptr;
  /// How many of the part's samples share one error of the blend: the window's weighting of its
  /// pixels follows where the projected dots fall, and every window over the same dots weighs
  /// them alike. Windows W px wide overlap by (1 - k/W) per axis at k px apart, which sums to
  /// W^2 samples; a part with fewer samples shares one error among all of them. Each sample's
  /// blend variance counts this many times over, so the part's depth tells its lean no better
  /// than its independent windows do.
  double blend_share = 1;
  /// How many of the part's samples share their depth noise: a matcher's window `correlation_px`
  /// wide gives neighbouring samples most of their error in common, so over a part no wider than
  /// the window the noise moves and tilts its samples together rather than scattering them. As
  /// blend_share: min(W^2, the part's expected samples); 1 for independent noise.
  double noise_share = 1;

  /// Standard deviation of a sample at p_W along its line of sight.
  double RaySigma(const Eigen::Vector3d& p_W) const;
  /// Where a sample of the surface point m_W is expected, less m_W, given that segmentation
  /// kept it for standing `clearance` above the tray: near the clearance, only the samples
  /// whose noise moved them up along the line of sight (toward the camera) were kept, so their
  /// mean lies nearer the camera by sigma * lambda(a), lambda the inverse Mills ratio and
  /// a = (clearance - height of m) / (height noise). Without this a far part's fit is drawn
  /// toward the camera by its lowest samples (0.5 mm at 1.5 m).
  Eigen::Vector3d SelectionShift(const Eigen::Vector3d& p_W, const Eigen::Vector3d& m_W) const;
  /// How far outward of a curved surface (`normal_W`, curving along `bend_W` = direction times
  /// curvature 1/R) a sample's nearest surface point lies on average: with s the noise across
  /// the normal along the bend, sqrt(R^2 + s^2) - R, about s^2 / (2 R) (a ray's noise of 3.5 mm
  /// at 1.5 m puts a 5 mm-radius part 0.3 mm nearer the camera without it).
  Eigen::Vector3d CurvatureShift(const Eigen::Vector3d& p_W, const Eigen::Vector3d& normal_W,
                                 const Eigen::Vector3d& bend_W) const;

  /// What the sensor makes of the sample at p_W matched to surface point `m` (part pose
  /// X_WP): where it is expected, less m (the selection and curvature shifts together), and
  /// the variance of its residual along m's normal: small across the line of sight, the
  /// stereo depth error along it, and the spread of the curvature shift (its own size).
  struct Expectation {
    Eigen::Vector3d offset_W = Eigen::Vector3d::Zero();
    double normal_variance = 0;
    /// The share of normal_variance the blend's spread makes (0 without a blend).
    double blend_variance = 0;
  };
  /// `blend_W`: the window's offset of the sample (WindowBlend::Offsets), which moves its
  /// height against the clearance as well.
  Expectation Expect(const Eigen::Vector3d& p_W, const SurfacePoint& m,
                     const Eigen::Isometry3d& X_WP,
                     const Eigen::Vector3d& blend_W = Eigen::Vector3d::Zero()) const;
};

/// Cauchy's constant of 95 % efficiency on Gaussian residuals, for the robust loss of depth
/// residuals in standard deviations (ICP and the outline refinement alike).
inline constexpr double kCauchy = 2.385;

IcpResult AlignModel(const ModelIndex& model, const std::vector<Eigen::Vector3d>& scene_W,
                     const Eigen::Isometry3d& X_WP_start, const IcpRules& rules,
                     const IcpAnchor* anchor = nullptr, const IcpSensor* sensor = nullptr);

/// RMS distance and inlier fraction of `scene_W` against the model at X_WP (matched as
/// AlignModel matches).
void ScoreAlignment(const ModelIndex& model, const std::vector<Eigen::Vector3d>& scene_W,
                    const Eigen::Isometry3d& X_WP, double max_correspondence, double* rmse,
                    double* inlier_fraction, const IcpSensor* sensor = nullptr);

/// The covariance of a pose from an information matrix (the Gauss-Newton normal equations of
/// residuals in standard deviations), inverted on the directions it observes: rotation about a
/// round part's axis is not observed and contributes nothing.
Eigen::Matrix<double, 6, 6> InvertInformation(const Eigen::Matrix<double, 6, 6>& information);

/// The standard deviation of residuals in standard deviations that outliers do not sway:
/// 1.4826 times the median absolute value (1 for Gaussian residuals of the modelled noise).
double RobustSpread(std::vector<double> z);

/// How uncertain a pose's grasp is: the grasp point's covariance (world, m^2) and the axis
/// direction's standard deviation (radians, the larger of its two directions).
struct GraspUncertainty {
  Eigen::Matrix3d point_covariance = Eigen::Matrix3d::Zero();
  double axis_sigma = 0;
  /// Standard deviation of the grasp point along a unit direction.
  double SigmaAlong(const Eigen::Vector3d& direction) const;
};
GraspUncertainty UncertaintyAt(const PoseCovariance& covariance, const Eigen::Isometry3d& X_WP,
                               const Eigen::Vector3d& point_W);

}  // namespace traytwin::perception

#include "perception/cell_thresholds.h"

#include <algorithm>
#include <cmath>

namespace traytwin::perception {
namespace {

// The paper's fixed numbers, and traytwin's for the paper's cell where the paper gives none.
struct PaperPreset {
  static constexpr double surface_clearance = 0.003;
  static constexpr double grow_distance = 0.003;
  static constexpr double line_inlier = 0.004;
  static constexpr double plane_inlier = 0.002;
  static constexpr double max_correspondence = 0.002;
  static constexpr double mse_change = 1e-7;  // 0.1 mm^2
  static constexpr double transformation_epsilon = 1e-9;
  static constexpr double max_rmse = 0.0025;
  static constexpr double max_bottom_offset = 0.003;
  static constexpr int min_found_points = 8;
  static constexpr int min_points = 25;
  static constexpr double jaw_clearance = 0.001;
};

// Upper tail of the standard normal distribution.
double NormalTail(double k) { return 0.5 * std::erfc(k / std::sqrt(2.0)); }

template <typename T>
T Pick(const std::optional<T>& given, bool paper, T paper_value, T derived) {
  if (given) return *given;
  return paper ? paper_value : derived;
}

// How many of an empty hole's samples pass the clearance (`false_points`), the fewest that tell a
// part (`min_found_points`), and how many a part standing in the hole gives (`expected_points`),
// from the sensor's figures `t` already holds at this hole.
void ResolvePointCounts(const PerceptionOptions& o, bool paper, const CellModel& cell,
                        double exposed, HoleThresholds* out) {
  HoleThresholds& t = *out;
  const PartDims& part = cell.part;
  const double fx = cell.camera.intrinsics.fx;
  const double hole_radius = 0.5 * cell.tray.hole_diameter;
  const double view_sin = std::sqrt(std::max(0.0, 1 - t.view_cos * t.view_cos));
  const double k = kNoiseSigmas;
  // an empty hole: the tray's samples in the ring around its rim that its volume reaches
  // (noise along the surface, and the volume widening with height) pass the clearance with
  // the normal tail probability
  const double width = k * t.sigma_horizontal + t.surface_clearance * std::tan(cell.max_lean);
  const double ring_area = 2 * M_PI * hole_radius * width + M_PI * width * width;
  // pixels of an area A facing the line of sight at `range`: A fx^2 / (z range)
  const double per_area = fx * fx / (t.depth * t.range);
  const double tail = t.sigma_height > 0 ? NormalTail(t.surface_clearance / t.sigma_height) : 0.0;
  t.false_points = ring_area * t.view_cos * per_area * tail;
  t.min_found_points = Pick(o.segmentation.min_found_points, paper, PaperPreset::min_found_points,
                            PoissonThreshold(t.false_points, kEmptyHoleFalseRate, 3));
  // the part above the clearance: its side (2r wide, foreshortened by the view) and its top
  const double shown = std::max(0.0, exposed - t.surface_clearance);
  t.expected_points =
      (2 * part.radius * shown * view_sin + M_PI * part.radius * part.radius * t.view_cos) *
      per_area;
}

HoleThresholds Resolve(const PerceptionOptions& o, const CellModel& cell,
                       const Eigen::Vector3d& hole_W) {
  const bool paper = o.thresholds == ThresholdPreset::kPaper;
  const PartDims& part = cell.part;
  const TrayPrior& tray = cell.tray;
  const double fx = cell.camera.intrinsics.fx;
  const Eigen::Vector3d up = tray.X_WT.linear().col(2);
  const double hole_radius = 0.5 * tray.hole_diameter;
  const double exposed = std::max(0.0, part.length - tray.hole_depth);

  HoleThresholds t;
  // the cell at the middle of the part's exposed length
  const Eigen::Vector3d q_W = hole_W + 0.5 * exposed * up;
  const Eigen::Vector3d camera_W = cell.camera.X_WC.translation();
  const Eigen::Vector3d ray = q_W - camera_W;
  t.range = std::max(1e-6, ray.norm());
  t.depth = std::max(1e-6, (cell.camera.X_WC.inverse() * q_W).z());
  t.view_cos = std::fabs(ray.dot(up)) / t.range;
  const double view_sin = std::sqrt(std::max(0.0, 1 - t.view_cos * t.view_cos));
  t.sigma_z = cell.noise.AxialSigma(t.depth, fx);
  t.sigma_ray = t.sigma_z * t.range / t.depth;
  t.sigma_lateral = cell.noise.LateralSigma(t.depth, fx);
  t.footprint = DepthNoise::Footprint(t.depth, fx);
  // a tray sample moves along its line of sight: by cos(view) of it in height, by sin(view)
  // along the surface
  t.sigma_height = std::hypot(t.sigma_ray * t.view_cos, cell.tray_plane_sigma);
  t.sigma_horizontal = std::hypot(t.sigma_ray * view_sin, t.sigma_lateral);
  t.prior_sigma = std::max(2e-4, 0.5 * (hole_radius - part.radius));
  t.prior_vertical_sigma = std::max(1e-3, part.radius * std::sin(cell.max_lean));
  const double k = kNoiseSigmas;
  const double s = cell.model_spacing;

  t.surface_clearance =
      Pick(o.segmentation.surface_clearance, paper, PaperPreset::surface_clearance,
           std::max(k * t.sigma_height, 2 * cell.noise.depth_unit));
  // two samples grow_radius_px apart on a surface seen at the view angle, each with its noise
  // along the line of sight
  const double span = o.segmentation.grow_radius_px * t.footprint / std::max(0.3, t.view_cos);
  t.grow_distance = Pick(o.segmentation.grow_distance, paper, PaperPreset::grow_distance,
                         std::hypot(span, k * std::sqrt(2.0) * t.sigma_ray));
  t.line_inlier = Pick(o.coarse.line_inlier, paper, PaperPreset::line_inlier,
                       std::hypot(0.8 * part.radius, 2 * t.sigma_ray));
  t.plane_inlier = Pick(o.coarse.plane_inlier, paper, PaperPreset::plane_inlier,
                        std::hypot(0.4 * part.radius, 2 * t.sigma_ray));
  // a sample within three standard deviations of its surface, whichever way the surface
  // faces, and no nearer than the paper's 2 mm (0.4 of its part's radius) that ICP's start
  // needs to close
  const double noise_reach =
      std::sqrt(std::pow(k * t.sigma_ray, 2) + std::pow(k * t.sigma_lateral, 2) + s * s);
  t.max_correspondence = Pick(o.icp.max_correspondence, paper, PaperPreset::max_correspondence,
                              std::max(0.4 * part.radius, noise_reach));
  // the mean squared distance is mostly noise: it changes by the square of a step, so a tenth
  // of a pixel's footprint is the step below which it stops
  t.mse_change =
      Pick(o.icp.mse_change, paper, PaperPreset::mse_change, std::pow(0.1 * t.footprint, 2));
  t.transformation_epsilon = Pick(o.icp.transformation_epsilon, paper,
                                  PaperPreset::transformation_epsilon, 1e-3 * t.footprint);
  // the RMS distance of a sample to the model: its noise along the normal (a cylinder's side
  // faces the line of sight with cos^2 2/3 on average), the model's point spacing; twice
  // that, and no less than 0.1 mm of model tolerance
  const double rms = std::sqrt(2.0 / 3 * t.sigma_ray * t.sigma_ray +
                               1.0 / 3 * t.sigma_lateral * t.sigma_lateral + s * s / 6);
  t.max_rmse = Pick(o.acceptance.max_rmse, paper, PaperPreset::max_rmse, std::max(1e-4, 2 * rms));
  t.max_bottom_offset =
      Pick(o.acceptance.max_bottom_offset, paper, PaperPreset::max_bottom_offset,
           k * std::hypot(std::max(t.prior_sigma, t.prior_vertical_sigma), t.sigma_lateral));
  t.min_points = Pick(o.segmentation.min_points, paper, PaperPreset::min_points, kPoseUnknowns + 3);
  ResolvePointCounts(o, paper, cell, exposed, &t);
  return t;
}

}  // namespace

double JawClearance(const PerceptionOptions& options, double sigma_closing) {
  return Pick(options.grasp.clearance, options.thresholds == ThresholdPreset::kPaper,
              PaperPreset::jaw_clearance, kNoiseSigmas * sigma_closing + kPadLandingTolerance);
}

bool JawClearanceIsDerived(const PerceptionOptions& options) {
  return !options.grasp.clearance && options.thresholds != ThresholdPreset::kPaper;
}

int PoissonThreshold(double lambda, double rate, int floor) {
  if (!(lambda > 0)) return floor;
  // P(N >= n) = 1 - sum_{i < n} e^-l l^i / i!
  double term = std::exp(-lambda), below = 0;
  int n = 0;
  while (n < 100000) {
    below += term;  // P(N <= n)
    ++n;
    if (1 - below <= rate) break;
    term *= lambda / n;
  }
  return std::max(floor, n);
}

HoleThresholds ResolveHoleThresholds(const PerceptionOptions& options, const CellModel& cell,
                                     size_t h) {
  return Resolve(options, cell, cell.tray.holes.at(h).p_W);
}

HoleThresholds ResolveTrayCentreThresholds(const PerceptionOptions& options,
                                           const CellModel& cell) {
  return Resolve(options, cell, cell.tray.X_WT.translation());
}

DepthNoise ResolveSensor(const SensorOptions& options, const DepthNoise& fallback,
                         double depth_unit) {
  DepthNoise n = fallback;
  if (options.baseline) n.baseline = *options.baseline;
  if (options.subpixel_px) n.subpixel_px = *options.subpixel_px;
  if (options.lateral_px) n.lateral_px = *options.lateral_px;
  if (options.correlation_px) n.correlation_px = *options.correlation_px;
  if (options.window_px) n.window_px = *options.window_px;
  if (depth_unit > 0) n.depth_unit = depth_unit;
  return n;
}

}  // namespace traytwin::perception

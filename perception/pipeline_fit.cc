#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <optional>

#include "common/errors.h"
#include "common/lean.h"
#include "common/rng.h"
#include "perception/pipeline.h"
#include "perception/pipeline_internal.h"
#include "perception/segmentation.h"
#include "perception/silhouette.h"
#include "perception/skew.h"
#include "perception/window_blend.h"

// The fit of one hole's part (Pipeline::FitHole and what it calls): the coarse axis and plane,
// ICP against the model with the hole prior and the sensor's noise, the outline refinement,
// the outline alone where the depth has too few samples, and the checks a pose passes.

namespace traytwin::perception {
namespace {

// Whether hole h is the nearest hole (horizontally) to the centroid of `points_W`.
bool NearestHoleIs(size_t h, const std::vector<Eigen::Vector3d>& points_W, const TrayPrior& tray) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : points_W) c += p;
  const Eigen::Isometry3d X_TW = tray.X_WT.inverse();
  c = X_TW * (c / static_cast<double>(points_W.size()));
  size_t best = h;
  double best_d = INFINITY;
  for (size_t k = 0; k < tray.holes.size(); ++k) {
    const Eigen::Vector3d hk = X_TW * tray.holes[k].p_W;
    const double d = std::hypot(hk.x() - c.x(), hk.y() - c.y());
    if (d < best_d) {
      best_d = d;
      best = k;
    }
  }
  return best == h;
}

// How the localisation's uncertainty (a motion of the tray in its own frame) moves a part whose
// origin is at `origin_W`, as a motion about that origin in the world.
PoseCovariance TrayMotionAt(const TrayLocalisation& found, const Eigen::Isometry3d& X_WT,
                            const Eigen::Vector3d& origin_W) {
  const Eigen::Matrix3d R = X_WT.linear();
  // the tray turned by w and moved by t (tray frame) moves o by w x o + t
  Eigen::Matrix<double, 6, 6> J = Eigen::Matrix<double, 6, 6>::Zero();
  J.topLeftCorner<3, 3>() = R;
  J.bottomLeftCorner<3, 3>() = -R * Skew(X_WT.inverse() * origin_W);
  J.bottomRightCorner<3, 3>() = R;
  return J * found.covariance * J.transpose();
}

// What the depth shows where a detection's mask is: the share of its pixels that have depth,
// and the median height of those above the tray's top (along `up` from `top_W`).
struct UnderMask {
  double fill = 0;
  double median_height = -INFINITY;
};

UnderMask DepthUnder(const Frame& frame, const Detection& d, const Eigen::Vector3d& up,
                     const Eigen::Vector3d& top_W) {
  UnderMask out;
  const cv::Rect box = d.box & cv::Rect(0, 0, frame.depth.cols, frame.depth.rows);
  if (box.empty() || d.mask.empty()) return out;
  int pixels = 0;
  std::vector<double> heights;
  for (int r = box.y; r < box.y + box.height; ++r) {
    const uint16_t* z = frame.depth.ptr<uint16_t>(r);
    const uint8_t* m = d.mask.ptr<uint8_t>(r - d.box.y);
    for (int c = box.x; c < box.x + box.width; ++c) {
      if (!m[c - d.box.x]) continue;
      ++pixels;
      if (z[c] == 0) continue;
      const Eigen::Vector3d p_W = frame.camera.X_WC * frame.camera.intrinsics.BackProject(
                                                          c, r, z[c] * frame.camera.depth_scale);
      heights.push_back(up.dot(p_W - top_W));
    }
  }
  if (pixels == 0) return out;
  out.fill = double(heights.size()) / pixels;
  if (!heights.empty()) {
    std::nth_element(heights.begin(), heights.begin() + heights.size() / 2, heights.end());
    out.median_height = heights[heights.size() / 2];
  }
  return out;
}

}  // namespace

// What the fit of one hole's part knows of the cell: the hole prior on its bottom, the
// sensor's noise (and the matcher's window over the part) and ICP's rules. Built in place: the
// sensor points at the blend.
struct Pipeline::HoleModel {
  HoleModel(size_t h, const Frame& frame, const TrayPrior& tray, const CellModel& cell,
            const HoleThresholds& th, const PartDims& part, const ModelIndex& model,
            const PerceptionOptions& options)
      : blend(Around(h, frame, tray, cell, part, model)) {
    const Eigen::Vector3d up = tray.X_WT.linear().col(2);
    // the bottom of the axis lies over the hole's floor, within the play of part in hole
    anchor.p_P = Eigen::Vector3d(0, 0, -0.5 * part.length);
    anchor.up_W = up;
    anchor.target_W = tray.holes[h].p_W - tray.hole_depth * up;
    // half the play across; up and down, the lift of a leaning part's bottom centre
    anchor.sigma = th.prior_sigma;
    anchor.vertical_sigma = th.prior_vertical_sigma;
    // the walls stop the lean: past it, a sample's lateral noise over the hole's depth
    anchor.max_lean = cell.max_lean;
    anchor.lean_sigma = std::max(1e-3, th.sigma_lateral / std::max(tray.hole_depth, 1e-3));
    sensor.camera_W = frame.camera.X_WC.translation();
    sensor.optical_axis_W = frame.camera.X_WC.linear().col(2);
    sensor.fx = frame.camera.intrinsics.fx;
    sensor.noise = cell.noise;
    sensor.lateral_sigma_px = options.icp.lateral_sigma_px;
    sensor.up_W = up;
    sensor.top_height = up.dot(tray.X_WT.translation());
    sensor.clearance = th.surface_clearance;
    // a matcher's window as wide as the part gives its samples one error in common, and draws
    // them toward what surrounds the part
    sensor.shared_sigma = th.sigma_ray * cell.noise.SharedShare(2 * part.radius / th.footprint);
    // samples within one window share their noise and their blend: each counts as many times
    // over as there are samples sharing it (IcpSensor::noise_share, blend_share), so a part no
    // wider than the window weighs like the few independent windows it holds
    auto sharing = [&](double window) {
      return std::clamp(window * window, 1.0, std::max(1.0, th.expected_points));
    };
    sensor.noise_share = sharing(cell.noise.correlation_px);
    if (blend.window() > 1) {
      sensor.blend = &blend;
      sensor.blend_share = sharing(blend.window());
    }
    prior = options.icp.hole_prior ? &anchor : nullptr;
    noise = options.icp.sensor_weights ? &sensor : nullptr;
    rules = RulesOf(options.icp, th);
  }
  HoleModel(const HoleModel&) = delete;
  HoleModel& operator=(const HoleModel&) = delete;

  static BlendScene Around(size_t h, const Frame& frame, const TrayPrior& tray,
                           const CellModel& cell, const PartDims& part, const ModelIndex& model) {
    BlendScene around;
    around.camera = &frame.camera;
    around.X_WT = tray.X_WT;
    around.hole_W = tray.holes[h].p_W;
    around.hole_radius = 0.5 * tray.hole_diameter;
    around.hole_depth = tray.hole_depth;
    around.part = part;
    around.cloud = model.cylinder ? nullptr : &model.model;
    around.baseline = cell.noise.baseline;
    around.window_px = static_cast<int>(std::lround(std::max(1.0, cell.noise.window_px))) | 1;
    return around;
  }

  // Upright over the hole's floor, turned about the axis as X is.
  Eigen::Isometry3d Upright(const Eigen::Isometry3d& X, double length) const {
    const Eigen::Vector3d& up = anchor.up_W;
    Eigen::Vector3d x_axis = X.linear().col(0) - X.linear().col(0).dot(up) * up;
    x_axis = x_axis.norm() > 1e-6 ? x_axis.normalized() : up.unitOrthogonal();
    Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
    out.linear().col(0) = x_axis;
    out.linear().col(1) = up.cross(x_axis);
    out.linear().col(2) = up;
    out.translation() = anchor.target_W + 0.5 * length * up;
    return out;
  }

  WindowBlend blend;
  IcpAnchor anchor;
  IcpSensor sensor;
  const IcpAnchor* prior = nullptr;
  const IcpSensor* noise = nullptr;
  IcpRules rules;
};

PartResult Pipeline::FitHole(size_t h, const HoleSegment& seg, const Frame& frame,
                             const TrayPrior& tray, const std::vector<Detection>& detections,
                             const CellModel& cell, const HoleThresholds& th,
                             const TrayLocalisation* world_from_tray, StageTimes* times) const {
  const PartDims& part = part_.shape;
  // a part's top stays within this horizontal distance of its hole's centre
  const double reach_out = 0.5 * tray.hole_diameter +
                           std::max(0.0, part.length - tray.hole_depth) * std::tan(cell.max_lean) +
                           2e-3 + kNoiseSigmas * th.sigma_horizontal;
  PartResult res;
  res.hole = tray.holes[h].hole;
  res.thresholds = th;
  res.detected = !seg.detections.empty();
  res.points = static_cast<int>(seg.points_W.size());
  const bool none_near = seg.seed_offset < 0 || seg.seed_offset > reach_out;
  if (none_near || res.points < th.min_found_points) {
    if (!res.detected) {
      res.status = PartStatus::kNotFound;
      res.reason = "nothing stands above the tray within " +
                   Format("%.1f mm of the hole's centre", reach_out * 1e3);
      return res;
    }
    // the image shows a part where the depth has (almost) nothing
    res.found = true;
    res.status = PartStatus::kTooFewPoints;
    res.reason =
        Format("detected in the image, but only %.0f depth points stand above the tray there",
               none_near ? 0 : res.points) +
        Format(" (a fit needs %.0f", th.min_points) +
        Format("; a part shows about %.0f pixels here)", th.expected_points);
    if (none_near) res.points = 0;
    return FitOutlineOnly(h, seg, frame, tray, detections, cell, th, world_from_tray, times,
                          std::move(res), seg.points_W);
  }
  // a neighbour leaning this way can reach into a region-grown crop: points whose centre lies
  // nearer another hole belong to that hole's part (the volumes have split them already)
  if (options_.segmentation.grouping == GroupingKind::kRegionGrowing &&
      !NearestHoleIs(h, seg.points_W, tray)) {
    res.status = PartStatus::kNotFound;
    res.reason = "the points near the hole belong to a neighbouring part";
    return res;
  }
  res.found = true;
  if (res.points < th.min_points) {
    res.status = PartStatus::kTooFewPoints;
    res.reason =
        Format("%.0f depth points on the part; a fit needs %.0f", res.points, th.min_points) +
        Format(" (a part shows about %.0f pixels here)", th.expected_points);
    return FitOutlineOnly(h, seg, frame, tray, detections, cell, th, world_from_tray, times,
                          std::move(res), seg.points_W);
  }

  auto t = Clock::now();
  const Eigen::Vector3d up = tray.X_WT.linear().col(2);
  const Eigen::Vector3d camera = frame.camera.X_WC.translation();
  Rng rng(DeriveSeed(seed_, static_cast<uint64_t>(RngStream::kPerception), h));
  const CoarsePose coarse = EstimateCoarsePose(seg.points_W, up, camera, part, options_.coarse,
                                               th.line_inlier, th.plane_inlier, rng);
  // parts stand in holes: the tray's normal is always a start as well, which rescues the
  // fits where the few points of a small part make the line fit point astray
  const CoarsePose upright =
      options_.coarse.tray_normal_start
          ? EstimateCoarsePose(seg.points_W, up, camera, part, options_.coarse, th.line_inlier,
                               th.plane_inlier, rng, &up)
          : CoarsePose{};
  times->coarse += Ms(t);
  if (!coarse.ok && !upright.ok) {
    res.status = PartStatus::kRansacFailed;
    res.reason = coarse.reason;
    return res;
  }

  const HoleModel hm(h, frame, tray, cell, th, part, *model_, options_);
  t = Clock::now();
  const int starts = options_.coarse.init == InitKind::kMultiStart ? options_.coarse.starts : 1;
  IcpResult best;
  best.rmse = INFINITY;
  for (const CoarsePose* c : {&coarse, &upright}) {
    if (!c->ok) continue;
    for (int s = 0; s < starts; ++s) {
      Eigen::Isometry3d start_pose = c->X_WP;
      start_pose.linear() =
          c->X_WP.linear() *
          Eigen::AngleAxisd(2 * M_PI * s / starts, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      const IcpResult icp =
          AlignModel(*model_, seg.points_W, start_pose, hm.rules, hm.prior, hm.noise);
      if (!(best.rmse <= icp.rmse)) best = icp;
    }
  }
  times->icp += Ms(t);
  res.rmse = best.rmse;
  res.inlier_fraction = best.inlier_fraction;
  res.icp_iterations = best.iterations;
  res.icp_stop = IcpStopName(best.stop_rule);
  res.covariance = best.covariance;
  res.ray_shift = best.ray_shift;
  res.posed_by = PosedBy::kDepth;
  // the samples where the fit put them: moved by the error they share
  const std::vector<Eigen::Vector3d> shifted =
      best.ray_shift != 0 ? ShiftAlongRays(seg.points_W, camera, best.ray_shift)
                          : std::vector<Eigen::Vector3d>{};
  const std::vector<Eigen::Vector3d>& points_W = best.ray_shift != 0 ? shifted : seg.points_W;
  // the axis points out of the hole, whichever way ICP turned the symmetric model
  Eigen::Isometry3d X = best.X_WP;
  if (X.linear().col(2).dot(up) < 0) {
    X.linear() = X.linear() * Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  }
  // the outline in the image settles what the few noisy depth points leave open
  if (options_.refine.silhouette && !seg.detections.empty()) {
    t = Clock::now();
    if (RefineByOutline(h, seg, frame, tray, detections, hm, points_W, &X, &res)) {
      ScoreAlignment(*model_, points_W, X, hm.rules.max_correspondence, &res.rmse,
                     &res.inlier_fraction, hm.noise);
      res.posed_by = PosedBy::kDepthAndOutline;
    }
    times->silhouette += Ms(t);
  }
  // the outline against the depth, where a matcher's window blends the samples: where the
  // outline and the hole alone fit the outline better, past its noise, the depth pulled the pose
  // from what the image shows (a part narrower than the window reads as leaning into what lies
  // behind it, beyond what the blend's model predicts) and the outline poses it
  std::optional<PartResult> alone;
  if (res.posed_by == PosedBy::kDepthAndOutline && options_.refine.outline_only &&
      hm.sensor.blend) {
    alone =
        FitOutlineOnly(h, seg, frame, tray, detections, cell, th, world_from_tray, times, res, {});
    const Detection& d = detections[seg.detections.front()];
    if (alone->status == PartStatus::kOk &&
        OutlineFitsWorse(ObserveSilhouette(d.mask, d.box).contour.size(), res.outline_rms_px,
                         alone->outline_rms_px, options_.refine.outline_sigma_px)) {
      return *alone;
    }
  }
  const double max_rmse = RmseBound(th, hm, X, points_W);
  std::string too_poor;
  if (!std::isfinite(res.rmse) || res.rmse > max_rmse ||
      res.inlier_fraction < options_.acceptance.min_inlier_fraction) {
    too_poor = Format("RMS error %.2f mm", res.rmse * 1e3) +
               Format(" (at most %.2f mm), ", max_rmse * 1e3) +
               Format("%.0f %% of the points matched", 100 * res.inlier_fraction);
  }
  if (Accept(tray, cell, th, hm, X, world_from_tray, best.stop_rule == IcpStop::kNoCorrespondences,
             too_poor, &res)) {
    return res;
  }
  // the depth samples and the outline disagree past their noise: the outline, precise to a
  // pixel, and the hole alone pose the part where the outline fits (tried above already: its
  // pose, or why not after the depth's reason)
  if (!alone)
    return FitOutlineOnly(h, seg, frame, tray, detections, cell, th, world_from_tray, times,
                          std::move(res), {});
  if (alone->status == PartStatus::kOk) return *alone;
  res.reason += alone->reason;
  return res;
}

// The largest RMS distance of a fit's samples from the model: the cell's (th.max_rmse), widened
// where the matcher's window blends the part's samples by the spread of that blend (window_blend.h:
// blend / sqrt 3 along the line of sight, two thirds of it along a cylinder's normal on average),
// twice the expected RMS as the cell's bound is.
double Pipeline::RmseBound(const HoleThresholds& th, const HoleModel& hm,
                           const Eigen::Isometry3d& X,
                           const std::vector<Eigen::Vector3d>& points_W) const {
  const bool derived =
      !options_.acceptance.max_rmse && options_.thresholds != ThresholdPreset::kPaper;
  if (!derived || !hm.sensor.blend || points_W.empty()) return th.max_rmse;
  std::vector<Eigen::Vector3d> offsets;
  hm.blend.Offsets(X, points_W, &offsets);
  double sum2 = 0;
  for (const Eigen::Vector3d& b : offsets) sum2 += b.squaredNorm();
  const double spread2 = 2.0 / 3 * sum2 / (3 * offsets.size());
  return std::sqrt(th.max_rmse * th.max_rmse + 4 * spread2);
}

bool Pipeline::RefineByOutline(size_t h, const HoleSegment& seg, const Frame& frame,
                               const TrayPrior& tray, const std::vector<Detection>& detections,
                               const HoleModel& hm, const std::vector<Eigen::Vector3d>& points_W,
                               Eigen::Isometry3d* X, PartResult* res) const {
  const Detection& d = detections[seg.detections.front()];
  const SilhouetteObservation observed = ObserveSilhouette(d.mask, d.box);
  if (!observed.ok) return false;
  const SilhouetteInputs in{part_.shape,
                            frame.camera,
                            tray.X_WT,
                            tray.holes[h].p_W,
                            0.5 * tray.hole_diameter,
                            observed,
                            *model_,
                            points_W,
                            hm.sensor,
                            hm.prior,
                            hm.rules.max_correspondence,
                            options_.refine.outline_sigma_px};
  SilhouetteRefinement refined = RefineWithSilhouette(*X, in, options_.refine.iterations);
  if (options_.refine.upright_start) {
    // parts stand in holes: from upright over the hole's floor as well, the lower cost kept (a
    // part's few depth samples, drawn toward the tray, can lean the fit to the hole's limit)
    const SilhouetteRefinement from_up =
        RefineWithSilhouette(hm.Upright(*X, part_.shape.length), in, options_.refine.iterations);
    if (from_up.cost < refined.cost) refined = from_up;
  }
  *X = refined.X_WP;
  if (refined.covariance.trace() > 0) res->covariance = refined.covariance;
  res->outline_rms_px = refined.outline_rms_px;
  return true;
}

PartResult Pipeline::FitOutlineOnly(size_t h, const HoleSegment& seg, const Frame& frame,
                                    const TrayPrior& tray, const std::vector<Detection>& detections,
                                    const CellModel& cell, const HoleThresholds& th,
                                    const TrayLocalisation* world_from_tray, StageTimes* times,
                                    PartResult res,
                                    const std::vector<Eigen::Vector3d>& points_W) const {
  // a part the image shows where the depth has too few samples of it (a window matcher drew
  // them into the tray, or none were matched): the outline and the hole alone pose it, when the
  // outline fits within its noise
  if (!options_.refine.outline_only || !options_.refine.silhouette || seg.detections.empty())
    return res;
  // only where most of the part's pixels have depth and it stands at the tray's top or above
  // (the part drawn into the tray around it): missing depth says nothing of what stands there,
  // and depth below the top (a hole's floor) says the hole is empty, whatever the image shows
  const Detection& d = detections[seg.detections.front()];
  const Eigen::Vector3d up = tray.X_WT.linear().col(2);
  const UnderMask under = DepthUnder(frame, d, up, tray.X_WT.translation());
  if (under.fill < 0.5 || under.median_height < -th.surface_clearance) return res;
  const auto t = Clock::now();
  const HoleModel hm(h, frame, tray, cell, th, part_.shape, *model_, options_);
  PartResult posed = res;
  posed.ray_shift = 0;
  posed.icp_iterations = 0;
  posed.icp_stop.clear();
  Eigen::Isometry3d X = hm.Upright(Eigen::Isometry3d::Identity(), part_.shape.length);
  const bool refined = RefineByOutline(h, seg, frame, tray, detections, hm, points_W, &X, &posed);
  times->silhouette += Ms(t);
  const double outline_bound = kNoiseSigmas * options_.refine.outline_sigma_px + 0.5;
  if (!refined) return res;
  if (!(posed.outline_rms_px <= outline_bound)) {
    res.reason +=
        Format("; its outline fits no pose in the hole (%.1f px RMS", posed.outline_rms_px) +
        Format(", at most %.1f px)", outline_bound);
    return res;
  }
  posed.posed_by = PosedBy::kOutline;
  posed.rmse = 0;
  posed.inlier_fraction = 0;
  if (Accept(tray, cell, th, hm, X, world_from_tray, false, "", &posed)) return posed;
  res.reason += "; by its outline alone: " + posed.reason;
  return res;
}

// The checks a pose passes, in order: the fit converged with its bottom over the floor, the
// depth fit well enough (`too_poor`: why not; empty: it did), a lean the hole can hold; then
// the posed part's result. False, with res's status and reason, where it fails one.
bool Pipeline::Accept(const TrayPrior& tray, const CellModel& cell, const HoleThresholds& th,
                      const HoleModel& hm, const Eigen::Isometry3d& X,
                      const TrayLocalisation* world_from_tray, bool no_correspondences,
                      const std::string& too_poor, PartResult* res) const {
  const PartDims& part = part_.shape;
  const Eigen::Vector3d& up = hm.anchor.up_W;
  // a converged fit leaves the part standing in its hole: its bottom over the floor
  const double tilt = std::acos(std::clamp(X.linear().col(2).dot(up), -1.0, 1.0));
  const Eigen::Vector3d off = X * hm.anchor.p_P - hm.anchor.target_W;
  const double off_floor = std::fabs(off.dot(up)) - part.radius * std::sin(tilt);
  const double off_axis =
      (off - off.dot(up) * up).norm() - (0.5 * tray.hole_diameter - part.radius * std::cos(tilt));
  if (no_correspondences) {
    res->status = PartStatus::kIcpDiverged;
    res->reason = Format("no depth point lies within %.1f mm of the fitted part",
                         hm.rules.max_correspondence * 1e3);
    return false;
  }
  if (!X.matrix().allFinite() || std::max(off_floor, off_axis) > th.max_bottom_offset) {
    res->status = PartStatus::kIcpDiverged;
    res->reason = Format("the fitted part's bottom lies %.1f mm off its hole's floor",
                         std::max(off_floor, off_axis) * 1e3) +
                  Format(" (at most %.1f mm allowed)", th.max_bottom_offset * 1e3);
    return false;
  }
  if (!too_poor.empty()) {
    res->status = PartStatus::kFitTooPoor;
    res->reason = too_poor;
    return false;
  }
  // a pose the fit does not place within its own hole is no measurement
  const double position_sigma = std::sqrt(
      std::max(0.0, res->covariance.bottomRightCorner<3, 3>().eigenvalues().real().maxCoeff()));
  if (!(position_sigma <= 0.5 * tray.hole_diameter)) {
    res->status = PartStatus::kFitTooPoor;
    res->reason = Format("the fit places the part to %.1f mm (one standard deviation)",
                         position_sigma * 1e3) +
                  Format(", more than the hole's %.1f mm radius", 0.5e3 * tray.hole_diameter);
    return false;
  }
  if (tilt > cell.max_lean + 5 * M_PI / 180) {
    res->status = PartStatus::kFitTooPoor;
    res->reason = Format("estimated tilt %.1f deg exceeds the %.1f deg the hole allows",
                         tilt * 180 / M_PI, cell.max_lean * 180 / M_PI);
    return false;
  }
  // with the tray as the world's reference, where the frame placed the tray is uncertain too:
  // that moves the part with the tray
  if (world_from_tray)
    res->covariance += TrayMotionAt(*world_from_tray, tray.X_WT, X.translation());
  res->X_WP = X;
  res->axis_W = X.linear().col(2);
  res->tilt = tilt;
  // posed; the grasp is chosen once every part is (ChooseGrasps)
  res->status = PartStatus::kOk;
  res->reason.clear();
  return true;
}

}  // namespace traytwin::perception

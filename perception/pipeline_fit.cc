#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <optional>

#include "common/errors.h"
#include "common/lean.h"
#include "common/rng.h"
#include "perception/pipeline.h"
#include "perception/pipeline_hole_model.h"
#include "perception/pipeline_internal.h"
#include "perception/segmentation.h"
#include "perception/silhouette.h"
#include "perception/skew.h"
#include "perception/window_blend.h"

// The fit of one hole's part by its depth (Pipeline::FitHole): the coarse axis and plane, ICP
// against the model with the hole prior and the sensor's noise, then the outline's checks and
// the pose's (pipeline_checks.cc).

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

}  // namespace

// Hole h's part refused before any fit, where the depth shows too little of it (posed by its
// outline alone where the image shows it), or none when a fit can go ahead; `out` holds what
// the segment gave either way.
std::optional<PartResult> Pipeline::RefuseBeforeFit(size_t h, const HoleSegment& seg,
                                                    const Frame& frame, const TrayPrior& tray,
                                                    const std::vector<Detection>& detections,
                                                    const CellModel& cell, const HoleThresholds& th,
                                                    const TrayLocalisation* world_from_tray,
                                                    StageTimes* times, PartResult* out) const {
  const PartDims& part = part_.shape;
  // a part's top stays within this horizontal distance of its hole's centre
  const double reach_out = 0.5 * tray.hole_diameter +
                           std::max(0.0, part.length - tray.hole_depth) * std::tan(cell.max_lean) +
                           2e-3 + kNoiseSigmas * th.sigma_horizontal;
  PartResult& res = *out;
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

  return std::nullopt;
}

// The depth's best fit `best` concluded: refined by the outline, checked against the outline
// alone where a matcher's window blends the samples, and accepted, or posed by the outline
// alone where the depth and the outline disagree past their noise.
PartResult Pipeline::ConcludeFit(size_t h, const HoleSegment& seg, const Frame& frame,
                                 const TrayPrior& tray, const std::vector<Detection>& detections,
                                 const CellModel& cell, const HoleThresholds& th,
                                 const TrayLocalisation* world_from_tray, const HoleModel& hm,
                                 const IcpResult& best, StageTimes* times, PartResult res) const {
  const Eigen::Vector3d up = tray.X_WT.linear().col(2);
  const Eigen::Vector3d camera = frame.camera.X_WC.translation();
  auto t = Clock::now();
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
PartResult Pipeline::FitHole(size_t h, const HoleSegment& seg, const Frame& frame,
                             const TrayPrior& tray, const std::vector<Detection>& detections,
                             const CellModel& cell, const HoleThresholds& th,
                             const TrayLocalisation* world_from_tray, StageTimes* times) const {
  PartResult res;
  if (std::optional<PartResult> refused = RefuseBeforeFit(h, seg, frame, tray, detections, cell, th,
                                                          world_from_tray, times, &res)) {
    return *refused;
  }
  const PartDims& part = part_.shape;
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
  return ConcludeFit(h, seg, frame, tray, detections, cell, th, world_from_tray, hm, best, times,
                     std::move(res));
}

}  // namespace traytwin::perception

#include "perception/pipeline.h"

#include <chrono>
#include <cmath>
#include <cstdio>

#include "common/errors.h"
#include "common/lean.h"
#include "common/rng.h"
#include "perception/onnx_detector.h"
#include "perception/segmentation.h"
#include "perception/silhouette.h"

namespace traytwin::perception {
namespace {

using Clock = std::chrono::steady_clock;

double Ms(Clock::time_point since) {
  return std::chrono::duration<double, std::milli>(Clock::now() - since).count();
}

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

const char* StatusName(PartStatus status) {
  switch (status) {
    case PartStatus::kOk: return "ok";
    case PartStatus::kNotFound: return "not found";
    case PartStatus::kTooFewPoints: return "too few points";
    case PartStatus::kRansacFailed: return "RANSAC failed";
    case PartStatus::kIcpDiverged: return "ICP diverged";
    case PartStatus::kFitTooPoor: return "fit too poor";
    case PartStatus::kDoesNotFit: return "does not fit the gripper";
    case PartStatus::kOutOfReach: return "out of reach";
  }
  return "?";
}

Pipeline::Pipeline(PerceptionOptions options, PartModel part, GripperShape gripper, uint64_t seed)
    : options_(std::move(options)), part_(std::move(part)), gripper_(gripper), seed_(seed) {
  const uint64_t cloud_seed = DeriveSeed(seed_, static_cast<uint64_t>(RngStream::kPerception), 1u << 20);
  ModelCloud cloud = part_.mesh ? SampleMesh(*part_.mesh, options_.icp.model_points, cloud_seed)
                                : SampleCylinder(part_.shape.radius, part_.shape.length,
                                                 options_.icp.model_points, cloud_seed);
  model_ = std::make_unique<ModelIndex>(std::move(cloud));
}

std::unique_ptr<Detector> MakeDetector(const DetectorOptions& options, const PartShape& part,
                                       const TrayPrior& tray, const GroundTruth* truth,
                                       uint64_t seed) {
  if (options.kind == DetectorKind::kClassical) {
    return MakeClassicalDetector(options.classical, part, tray.hole_depth);
  }
  if (options.kind == DetectorKind::kOnnx) return MakeOnnxDetector(options.onnx);
  if (!truth) throw InputError("gt.json", 0, "", "the oracle detector needs the frame's ground truth");
  return MakeOracleDetector(options.oracle, *truth, seed);
}

Pipeline::Segmentation Pipeline::Segment(const Frame& frame, const TrayPrior& tray,
                                         const std::vector<Detection>& detections) const {
  const SegmentationOptions& so = options_.segmentation;
  const PartShape& part = part_.shape;
  Segmentation seg;
  seg.max_lean = MaxLean(0.5 * tray.hole_diameter, tray.hole_depth, part.radius);
  cv::Rect roi = VirtualBoxesFootprint(frame, tray, part, so, seg.max_lean);
  for (const Detection& d : detections) roi = roi.area() ? (roi | d.box) : d.box;
  const TrayPointImage points(frame, tray.X_WT, roi);
  seg.detection_hole = AssociateDetections(detections, points, frame, tray,
                                           std::max(0.0, part.length - tray.hole_depth), so);
  seg.holes.reserve(tray.holes.size());
  for (size_t h = 0; h < tray.holes.size(); ++h) {
    seg.holes.push_back(SegmentHole(static_cast<int>(h), frame, tray, part, seg.max_lean, points,
                                    detections, seg.detection_hole, so));
  }
  return seg;
}

PartResult Pipeline::FitHole(size_t h, const HoleSegment& seg, const Frame& frame,
                             const TrayPrior& tray, const std::vector<Detection>& detections,
                             double max_lean, const ReachCheck& reach, StageTimes* times) const {
  const SegmentationOptions& so = options_.segmentation;
  const PartShape& part = part_.shape;
  const Eigen::Vector3d up = tray.X_WT.linear().col(2);
  const Eigen::Vector3d diagonal = tray.X_WT.linear() * Eigen::Vector3d(1, 1, 0).normalized();
  const Eigen::Vector3d camera = frame.camera.X_WC.translation();
  // a part's top stays within this horizontal distance of its hole's centre
  const double reach_out = 0.5 * tray.hole_diameter +
                           std::max(0.0, part.length - tray.hole_depth) * std::tan(max_lean) + 2e-3;
  PartResult res;
  res.hole = tray.holes[h].hole;
  res.detected = !seg.detections.empty();
  res.points = static_cast<int>(seg.points_W.size());
  if (seg.seed_offset < 0 || seg.seed_offset > reach_out || res.points < so.min_found_points) {
    if (res.detected) {
      // the image shows a part where the depth has (almost) nothing: missing depth
      res.found = true;
      res.status = PartStatus::kTooFewPoints;
      res.reason = Format("detected in the image, but only %.0f depth points stand above the tray there (a fit needs %.0f)",
                          seg.seed_offset < 0 || seg.seed_offset > reach_out ? 0 : res.points, so.min_points);
      return res;
    }
    res.status = PartStatus::kNotFound;
    res.reason = "nothing stands above the tray within " + Format("%.1f mm of the hole's centre", reach_out * 1e3);
    return res;
  }
  // a neighbour leaning this way can reach into this hole's crop: points whose centre lies
  // nearer another hole belong to that hole's part
  if (!NearestHoleIs(h, seg.points_W, tray)) {
    res.status = PartStatus::kNotFound;
    res.reason = "the points near the hole belong to a neighbouring part";
    return res;
  }
  res.found = true;
  if (res.points < so.min_points) {
    res.status = PartStatus::kTooFewPoints;
    res.reason = Format("%.0f depth points on the part; a fit needs %.0f", res.points, so.min_points);
    return res;
  }

  auto t = Clock::now();
  Rng rng(DeriveSeed(seed_, static_cast<uint64_t>(RngStream::kPerception), h));
  const CoarsePose coarse = EstimateCoarsePose(seg.points_W, up, camera, part, options_.coarse, rng);
  // parts stand in holes: the tray's normal is always a start as well, which rescues the
  // fits where the few points of a small part make the line fit point astray
  const CoarsePose upright =
      options_.coarse.tray_normal_start
          ? EstimateCoarsePose(seg.points_W, up, camera, part, options_.coarse, rng, &up)
          : CoarsePose{};
  times->coarse += Ms(t);
  if (!coarse.ok && !upright.ok) {
    res.status = PartStatus::kRansacFailed;
    res.reason = coarse.reason;
    return res;
  }

  // the bottom of the axis lies over the hole's floor, within the play of part in hole
  IcpAnchor anchor;
  anchor.p_P = Eigen::Vector3d(0, 0, -0.5 * part.length);
  anchor.up_W = up;
  anchor.target_W = tray.holes[h].p_W - tray.hole_depth * up;
  // half the play across; up and down, the lift of a leaning part's bottom centre
  anchor.sigma = std::max(2e-4, 0.5 * (0.5 * tray.hole_diameter - part.radius));
  anchor.vertical_sigma = std::max(1e-3, part.radius * std::sin(max_lean));
  const IcpAnchor* prior = options_.icp.hole_prior ? &anchor : nullptr;
  IcpSensor sensor;
  sensor.camera_W = camera;
  sensor.fx = frame.camera.intrinsics.fx;
  sensor.depth_sigma_1m = options_.icp.depth_sigma_1m;
  sensor.lateral_sigma_px = options_.icp.lateral_sigma_px;
  const IcpSensor* noise = options_.icp.sensor_weights ? &sensor : nullptr;

  t = Clock::now();
  const int starts = options_.coarse.init == InitKind::kMultiStart ? options_.coarse.starts : 1;
  IcpResult best;
  best.rmse = INFINITY;
  for (const CoarsePose* c : {&coarse, &upright}) {
    if (!c->ok) continue;
    for (int s = 0; s < starts; ++s) {
      Eigen::Isometry3d start_pose = c->X_WP;
      start_pose.linear() = c->X_WP.linear() *
                            Eigen::AngleAxisd(2 * M_PI * s / starts, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      const IcpResult icp = AlignModel(*model_, seg.points_W, start_pose, options_.icp, prior, noise);
      if (!(best.rmse <= icp.rmse)) best = icp;
    }
  }
  times->icp += Ms(t);
  res.rmse = best.rmse;
  res.inlier_fraction = best.inlier_fraction;
  res.icp_iterations = best.iterations;
  res.icp_stop = best.stop_rule;
  // the axis points out of the hole, whichever way ICP turned the symmetric model
  Eigen::Isometry3d X = best.X_WP;
  if (X.linear().col(2).dot(up) < 0) {
    X.linear() = X.linear() * Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  }
  // the outline in the image settles what the few noisy depth points leave open
  if (options_.refine.silhouette && !seg.detections.empty()) {
    const Detection& d = detections[seg.detections.front()];
    const SilhouetteObservation observed = ObserveSilhouette(d.mask, d.box);
    if (observed.ok) {
      t = Clock::now();
      const SilhouetteInputs in{part,      frame.camera, tray.X_WT,     tray.holes[h].p_W,
                                0.5 * tray.hole_diameter, observed, *model_, seg.points_W,
                                sensor,    prior,        options_.icp.max_correspondence,
                                options_.refine.outline_sigma_px};
      const SilhouetteRefinement refined = RefineWithSilhouette(X, in, options_.refine.iterations);
      X = refined.X_WP;
      ScoreAlignment(*model_, seg.points_W, X, options_.icp.max_correspondence, &best.rmse,
                     &best.inlier_fraction);
      res.rmse = best.rmse;
      res.inlier_fraction = best.inlier_fraction;
      times->silhouette += Ms(t);
    }
  }
  // a converged fit leaves the part standing in its hole: its bottom over the floor
  const double tilt = std::acos(std::clamp(X.linear().col(2).dot(up), -1.0, 1.0));
  const Eigen::Vector3d off = X * anchor.p_P - anchor.target_W;
  const double off_floor = std::fabs(off.dot(up)) - part.radius * std::sin(tilt);
  const double off_axis = (off - off.dot(up) * up).norm() - (0.5 * tray.hole_diameter - part.radius * std::cos(tilt));
  if (best.stop_rule == "no correspondences" || !X.matrix().allFinite() ||
      std::max(off_floor, off_axis) > options_.acceptance.max_bottom_offset) {
    res.status = PartStatus::kIcpDiverged;
    res.reason = Format("the fitted part's bottom lies %.1f mm off its hole's floor", std::max(off_floor, off_axis) * 1e3) +
                 Format(" (at most %.1f mm allowed)", options_.acceptance.max_bottom_offset * 1e3);
    return res;
  }
  if (!std::isfinite(best.rmse) || best.rmse > options_.acceptance.max_rmse ||
      best.inlier_fraction < options_.acceptance.min_inlier_fraction) {
    res.status = PartStatus::kFitTooPoor;
    res.reason = Format("RMS error %.2f mm, ", best.rmse * 1e3) +
                 Format("%.0f %% of the points matched", 100 * best.inlier_fraction);
    return res;
  }
  if (tilt > max_lean + 5 * M_PI / 180) {
    res.status = PartStatus::kFitTooPoor;
    res.reason = Format("estimated tilt %.1f deg exceeds the %.1f deg the hole allows", tilt * 180 / M_PI,
                        max_lean * 180 / M_PI);
    return res;
  }

  t = Clock::now();
  const Grasp grasp = PlanGrasp(X, part, gripper_, up, diagonal, options_.grasp);
  times->grasp += Ms(t);
  res.X_WP = X;
  res.axis_W = X.linear().col(2);
  res.tilt = tilt;
  res.grasp = grasp;
  if (!grasp.fits) {
    res.status = PartStatus::kDoesNotFit;
    res.reason = grasp.reason;
    return res;
  }
  if (reach) {
    const std::string why = reach(grasp.p_W, grasp.yaw);
    if (!why.empty()) {
      res.status = PartStatus::kOutOfReach;
      res.reason = why;
      return res;
    }
  }
  res.status = PartStatus::kOk;
  return res;
}

FrameResult Pipeline::Run(const Frame& frame, const TrayPrior& tray, const Detector& detector,
                          const ReachCheck& reach) const {
  const auto start = Clock::now();
  FrameResult out;
  auto t = Clock::now();
  out.detections = detector.Detect(frame, tray);
  out.timing_ms["detection"] = Ms(t);

  t = Clock::now();
  const Segmentation seg = Segment(frame, tray, out.detections);
  out.detection_hole = seg.detection_hole;
  out.timing_ms["segmentation"] = Ms(t);

  StageTimes times;
  for (size_t h = 0; h < tray.holes.size(); ++h) {
    out.parts.push_back(FitHole(h, seg.holes[h], frame, tray, out.detections, seg.max_lean, reach, &times));
  }
  out.timing_ms["coarse"] = times.coarse;
  out.timing_ms["icp"] = times.icp;
  out.timing_ms["silhouette"] = times.silhouette;
  out.timing_ms["grasp"] = times.grasp;
  out.timing_ms["total"] = Ms(start);
  return out;
}

}  // namespace traytwin::perception

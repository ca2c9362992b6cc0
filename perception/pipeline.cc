#include "perception/pipeline.h"

#include <chrono>
#include <cmath>
#include <cstdio>

#include <Eigen/Eigenvalues>

#include "common/errors.h"
#include "common/lean.h"
#include "common/rng.h"
#include "perception/hole_volumes.h"
#include "perception/onnx_detector.h"
#include "perception/segmentation.h"
#include "perception/silhouette.h"
#include "perception/skew.h"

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
    case PartStatus::kNoClearGrasp: return "no collision-free grasp";
    case PartStatus::kTrayNotFound: return "tray not found";
  }
  return "?";
}

Pipeline::Pipeline(PerceptionOptions options, PartModel part, GripperShape gripper, uint64_t seed)
    : options_(std::move(options)), part_(std::move(part)), gripper_(gripper), seed_(seed) {
  const uint64_t cloud_seed = DeriveSeed(seed_, static_cast<uint64_t>(RngStream::kPerception), 1u << 20);
  ModelCloud cloud = part_.mesh ? SampleMesh(*part_.mesh, options_.icp.model_points, cloud_seed)
                                : SampleCylinder(part_.shape.radius, part_.shape.length,
                                                 options_.icp.model_points, cloud_seed);
  model_ = std::make_unique<ModelIndex>(std::move(cloud), part_.mesh || !options_.icp.exact_surface
                                                              ? std::nullopt
                                                              : std::optional<PartShape>(part_.shape));
  // uniform samples over the surface: each stands for area / count
  const double area = part_.mesh ? part_.mesh->Area()
                                 : 2 * M_PI * part_.shape.radius * (part_.shape.length + part_.shape.radius);
  model_spacing_ = std::sqrt(area / std::max(1, options_.icp.model_points));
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
                                         const std::vector<Detection>& detections,
                                         double tray_plane_sigma) const {
  const SegmentationOptions& so = options_.segmentation;
  const PartShape& part = part_.shape;
  Segmentation seg;
  seg.cell.camera = frame.camera;
  seg.cell.tray = tray;
  seg.cell.part = part;
  seg.cell.max_lean = MaxLean(0.5 * tray.hole_diameter, tray.hole_depth, part.radius);
  seg.cell.noise = ResolveSensor(options_.sensor, DepthNoise{}, frame.camera.depth_scale);
  seg.cell.model_spacing = model_spacing_;
  seg.cell.tray_plane_sigma = tray_plane_sigma;
  seg.centre = ResolveTrayCentreThresholds(options_, seg.cell);
  seg.thresholds.reserve(tray.holes.size());
  for (size_t h = 0; h < tray.holes.size(); ++h) seg.thresholds.push_back(ResolveHoleThresholds(options_, seg.cell, h));

  const double max_lean = seg.cell.max_lean;
  cv::Rect roi = VirtualBoxesFootprint(frame, tray, part, so, max_lean);
  for (const Detection& d : detections) roi = roi.area() ? (roi | d.box) : d.box;
  const TrayPointImage points(frame, tray.X_WT, roi);
  seg.detection_hole = AssociateDetections(detections, points, frame, tray,
                                           std::max(0.0, part.length - tray.hole_depth),
                                           seg.centre.surface_clearance);
  if (so.grouping == GroupingKind::kVolumes) {
    seg.holes = SegmentByVolumes(frame, tray, part, max_lean, points, detections, seg.detection_hole, so,
                                 seg.thresholds);
    return seg;
  }
  seg.holes.reserve(tray.holes.size());
  for (size_t h = 0; h < tray.holes.size(); ++h) {
    seg.holes.push_back(SegmentHole(static_cast<int>(h), frame, tray, part, max_lean, points,
                                    detections, seg.detection_hole, so, seg.thresholds[h]));
  }
  return seg;
}

PartResult Pipeline::FitHole(size_t h, const HoleSegment& seg, const Frame& frame,
                             const TrayPrior& tray, const std::vector<Detection>& detections,
                             const CellModel& cell, const HoleThresholds& th,
                             const TrayLocalisation* world_from_tray, StageTimes* times) const {
  const PartShape& part = part_.shape;
  const double max_lean = cell.max_lean;
  const Eigen::Vector3d up = tray.X_WT.linear().col(2);
  const Eigen::Vector3d camera = frame.camera.X_WC.translation();
  // a part's top stays within this horizontal distance of its hole's centre
  const double reach_out = 0.5 * tray.hole_diameter +
                           std::max(0.0, part.length - tray.hole_depth) * std::tan(max_lean) + 2e-3 +
                           kNoiseSigmas * th.sigma_horizontal;
  PartResult res;
  res.hole = tray.holes[h].hole;
  res.thresholds = th;
  res.detected = !seg.detections.empty();
  res.points = static_cast<int>(seg.points_W.size());
  if (seg.seed_offset < 0 || seg.seed_offset > reach_out || res.points < th.min_found_points) {
    if (res.detected) {
      // the image shows a part where the depth has (almost) nothing: missing depth
      res.found = true;
      res.status = PartStatus::kTooFewPoints;
      res.reason = Format("detected in the image, but only %.0f depth points stand above the tray there",
                          seg.seed_offset < 0 || seg.seed_offset > reach_out ? 0 : res.points) +
                   Format(" (a fit needs %.0f", th.min_points) +
                   Format("; a part shows about %.0f pixels here)", th.expected_points);
      return res;
    }
    res.status = PartStatus::kNotFound;
    res.reason = "nothing stands above the tray within " + Format("%.1f mm of the hole's centre", reach_out * 1e3);
    return res;
  }
  // a neighbour leaning this way can reach into a region-grown crop: points whose centre lies
  // nearer another hole belong to that hole's part (the volumes have split them already)
  if (options_.segmentation.grouping == GroupingKind::kRegionGrowing && !NearestHoleIs(h, seg.points_W, tray)) {
    res.status = PartStatus::kNotFound;
    res.reason = "the points near the hole belong to a neighbouring part";
    return res;
  }
  res.found = true;
  if (res.points < th.min_points) {
    res.status = PartStatus::kTooFewPoints;
    res.reason = Format("%.0f depth points on the part; a fit needs %.0f", res.points, th.min_points) +
                 Format(" (a part shows about %.0f pixels here)", th.expected_points);
    return res;
  }

  auto t = Clock::now();
  Rng rng(DeriveSeed(seed_, static_cast<uint64_t>(RngStream::kPerception), h));
  const CoarsePose coarse = EstimateCoarsePose(seg.points_W, up, camera, part, options_.coarse, th.line_inlier,
                                               th.plane_inlier, rng);
  // parts stand in holes: the tray's normal is always a start as well, which rescues the
  // fits where the few points of a small part make the line fit point astray
  const CoarsePose upright = options_.coarse.tray_normal_start
                                 ? EstimateCoarsePose(seg.points_W, up, camera, part, options_.coarse,
                                                      th.line_inlier, th.plane_inlier, rng, &up)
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
  anchor.sigma = th.prior_sigma;
  anchor.vertical_sigma = th.prior_vertical_sigma;
  // the walls stop the lean: past it, a sample's lateral noise over the hole's depth
  anchor.max_lean = max_lean;
  anchor.lean_sigma = std::max(1e-3, th.sigma_lateral / std::max(tray.hole_depth, 1e-3));
  const IcpAnchor* prior = options_.icp.hole_prior ? &anchor : nullptr;
  IcpSensor sensor;
  sensor.camera_W = camera;
  sensor.optical_axis_W = frame.camera.X_WC.linear().col(2);
  sensor.fx = frame.camera.intrinsics.fx;
  sensor.noise = cell.noise;
  sensor.lateral_sigma_px = options_.icp.lateral_sigma_px;
  sensor.up_W = up;
  sensor.top_height = up.dot(tray.X_WT.translation());
  sensor.clearance = th.surface_clearance;
  // a matcher's window as wide as the part gives its samples one error in common
  sensor.shared_sigma = th.sigma_ray * cell.noise.SharedShare(2 * part.radius / th.footprint);
  const IcpSensor* noise = options_.icp.sensor_weights ? &sensor : nullptr;
  const IcpRules rules = RulesOf(options_.icp, th);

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
      const IcpResult icp = AlignModel(*model_, seg.points_W, start_pose, rules, prior, noise);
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
  // the samples where the fit put them: moved by the error they share
  const std::vector<Eigen::Vector3d> shifted =
      best.ray_shift != 0 ? ShiftAlongRays(seg.points_W, camera, best.ray_shift) : std::vector<Eigen::Vector3d>{};
  const std::vector<Eigen::Vector3d>& points_W = best.ray_shift != 0 ? shifted : seg.points_W;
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
                                0.5 * tray.hole_diameter, observed, *model_, points_W,
                                sensor,    prior,        rules.max_correspondence,
                                options_.refine.outline_sigma_px};
      const SilhouetteRefinement refined = RefineWithSilhouette(X, in, options_.refine.iterations);
      X = refined.X_WP;
      if (refined.covariance.trace() > 0) res.covariance = refined.covariance;
      ScoreAlignment(*model_, points_W, X, rules.max_correspondence, &best.rmse, &best.inlier_fraction,
                     noise);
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
  if (best.stop_rule == IcpStop::kNoCorrespondences || !X.matrix().allFinite() ||
      std::max(off_floor, off_axis) > th.max_bottom_offset) {
    res.status = PartStatus::kIcpDiverged;
    res.reason = Format("the fitted part's bottom lies %.1f mm off its hole's floor", std::max(off_floor, off_axis) * 1e3) +
                 Format(" (at most %.1f mm allowed)", th.max_bottom_offset * 1e3);
    return res;
  }
  if (!std::isfinite(best.rmse) || best.rmse > th.max_rmse ||
      best.inlier_fraction < options_.acceptance.min_inlier_fraction) {
    res.status = PartStatus::kFitTooPoor;
    res.reason = Format("RMS error %.2f mm", best.rmse * 1e3) + Format(" (at most %.2f mm), ", th.max_rmse * 1e3) +
                 Format("%.0f %% of the points matched", 100 * best.inlier_fraction);
    return res;
  }
  if (tilt > max_lean + 5 * M_PI / 180) {
    res.status = PartStatus::kFitTooPoor;
    res.reason = Format("estimated tilt %.1f deg exceeds the %.1f deg the hole allows", tilt * 180 / M_PI,
                        max_lean * 180 / M_PI);
    return res;
  }

  // with the tray as the world's reference, where the frame placed the tray is uncertain too:
  // that moves the part with the tray
  if (world_from_tray) res.covariance += TrayMotionAt(*world_from_tray, tray.X_WT, X.translation());
  res.X_WP = X;
  res.axis_W = X.linear().col(2);
  res.tilt = tilt;
  // posed; the grasp is chosen once every part is (ChooseGrasps)
  res.status = PartStatus::kOk;
  return res;
}

double Pipeline::ChooseGrasps(const Segmentation& seg, const Frame& frame, const TrayPrior& tray,
                              const ReachCheck& reach, std::vector<PartResult>* parts) const {
  const PartShape& part = part_.shape;
  const Eigen::Vector3d up = tray.X_WT.linear().col(2);
  const Eigen::Vector3d diagonal = tray.X_WT.linear() * Eigen::Vector3d(1, 1, 0).normalized();
  const Eigen::Matrix3d across = Eigen::Matrix3d::Identity() - up * up.transpose();
  // the larger standard deviation of a point's covariance across the vertical
  auto HorizontalSigma = [&](const Eigen::Matrix3d& covariance) {
    const Eigen::Matrix3d c = across * covariance * across;
    return std::sqrt(std::max(0.0, Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(c, Eigen::EigenvaluesOnly)
                                       .eigenvalues()
                                       .maxCoeff()));
  };
  // every posed part is an obstacle to the others; any other hole's segment that holds as many
  // points as a part must show to be found is one by its points (a part not posed, or whose
  // points the hole's volume took from a neighbour leaning into it)
  const std::vector<PartResult>& all = *parts;
  GraspObstacles around;
  std::vector<int> obstacle_of(all.size(), -1);
  for (size_t h = 0; h < all.size(); ++h) {
    const PartResult& r = all[h];
    if (r.status == PartStatus::kOk) {
      GraspObstacles::Part n;
      n.bottom_W = r.X_WP * Eigen::Vector3d(0, 0, -0.5 * part.length);
      n.top_W = r.X_WP * Eigen::Vector3d(0, 0, 0.5 * part.length);
      n.radius = part.radius;
      n.sigma = HorizontalSigma(UncertaintyAt(r.covariance, r.X_WP, n.top_W).point_covariance);
      obstacle_of[h] = static_cast<int>(around.parts.size());
      around.parts.push_back(n);
    } else if (static_cast<int>(seg.holes[h].points_W.size()) >= seg.thresholds[h].min_found_points) {
      around.points_W.insert(around.points_W.end(), seg.holes[h].points_W.begin(), seg.holes[h].points_W.end());
    }
  }
  const Eigen::Vector3d camera = frame.camera.X_WC.translation();
  const Eigen::Vector3d optical_axis = frame.camera.X_WC.linear().col(2);
  double obstacle_reach = 0;
  for (size_t h = 0; h < parts->size(); ++h) {
    PartResult& res = (*parts)[h];
    if (res.status != PartStatus::kOk) continue;
    const Eigen::Vector3d g_W = GraspPoint(res.X_WP, part, options_.grasp);
    // the pose's uncertainty at a grasp point, the last one kept: every closing direction at
    // one height asks for the same point
    Eigen::Vector3d asked = Eigen::Vector3d::Constant(NAN);
    GraspUncertainty there;
    auto At = [&](const Eigen::Vector3d& p_W) -> const GraspUncertainty& {
      if (!(p_W == asked)) {
        there = UncertaintyAt(res.covariance, res.X_WP, p_W);
        asked = p_W;
      }
      return there;
    };
    // the jaws need room for the pose's uncertainty at the grasp along the closing direction
    const JawNeed jaw_need = [&](const Eigen::Vector3d& p_W, const Eigen::Vector3d& c) {
      return JawClearance(options_, At(p_W).SigmaAlong(c));
    };
    const GraspSigma sigma = [&](const Eigen::Vector3d& p_W) { return HorizontalSigma(At(p_W).point_covariance); };
    around.self = obstacle_of[h];
    // a sample's noise: along its line of sight (the larger) and across it
    const double z = (g_W - camera).dot(optical_axis);
    around.point_sigma = std::hypot(seg.cell.noise.AxialSigma(z, frame.camera.intrinsics.fx),
                                    seg.cell.noise.LateralSigma(z, frame.camera.intrinsics.fx));
    const GraspChoice choice = ChooseGrasp(res.X_WP, part, gripper_, up, diagonal, options_.grasp, jaw_need, sigma,
                                           around, reach);
    obstacle_reach = std::max(obstacle_reach, choice.obstacle_reach);
    res.grasp = choice.grasp;
    res.uncertainty = At(choice.grasp.p_W);
    res.grasp_clearance = choice.jaw_clearance;
    res.neighbour_clearance = choice.clearance;
    res.neighbour_clearance_needed = choice.clearance_needed;
    res.grasp_candidates = choice.candidates;
    res.clear_grasps = choice.clear;
    if (choice.feasible) continue;
    res.reason = choice.reason;
    if (!choice.grasp.fits) {
      res.status = PartStatus::kDoesNotFit;
      if (JawClearanceIsDerived(options_)) {
        const double sigma_closing = res.uncertainty.SigmaAlong(choice.grasp.closing_W);
        res.reason += Format(" (the pose is uncertain by %.2f mm along the closing direction", sigma_closing * 1e3) +
                      Format(": three of those and the pads' %.2f mm landing tolerance)", kPadLandingTolerance * 1e3);
      }
    } else if (choice.clear > 0) {
      res.status = PartStatus::kOutOfReach;
    } else {
      res.status = PartStatus::kNoClearGrasp;
    }
  }
  return obstacle_reach;
}

FrameResult Pipeline::Run(const Frame& given, const TrayPrior& given_tray, const Detector& detector,
                          const ReachCheck& reach, const FrameScope& scope) const {
  TT_DEMAND(scope.holes.empty() || scope.holes.size() == given_tray.holes.size());
  const auto start = Clock::now();
  FrameResult out;
  for (const char* stage : {"tray", "detection", "segmentation", "coarse", "icp", "silhouette", "grasp", "total"}) {
    out.timing_ms[stage] = 0;
  }
  out.reference = options_.tray.reference;
  // the tray in the frame first: the camera's pose corrected (the tray as reference), or the
  // tray moved (the camera as reference)
  Frame frame = given;
  TrayPrior tray = given_tray;
  const TrayLocalisation* world_from_tray = nullptr;
  auto t = Clock::now();
  if (options_.tray.localise) {
    out.localised = true;
    out.tray_found = scope.tray ? *scope.tray
                                : LocaliseTray(given, given_tray,
                                               ResolveSensor(options_.sensor, DepthNoise{}, given.camera.depth_scale),
                                               options_.tray.localisation);
    out.timing_ms["tray"] = Ms(t);
    if (!out.tray_found.ok) {
      for (const TrayHole& h : given_tray.holes) {
        PartResult r;
        r.hole = h.hole;
        r.status = PartStatus::kTrayNotFound;
        r.reason = "the tray was not found in the frame: " + out.tray_found.reason;
        out.parts.push_back(r);
      }
      out.X_WC = given.camera.X_WC;
      out.X_WT = given_tray.X_WT;
      out.timing_ms["total"] = Ms(start);
      return out;
    }
    if (options_.tray.reference == TrayReference::kTray) {
      frame.camera.X_WC = given_tray.X_WT * out.tray_found.X_WT.inverse() * given.camera.X_WC;
      world_from_tray = &out.tray_found;
    } else {
      tray = RelocatedTray(given_tray, out.tray_found);
    }
  }
  out.X_WC = frame.camera.X_WC;
  out.X_WT = tray.X_WT;

  t = Clock::now();
  out.detections = detector.Detect(frame, tray);
  out.timing_ms["detection"] = Ms(t);

  t = Clock::now();
  const Segmentation seg = Segment(frame, tray, out.detections, out.localised ? out.tray_found.position_sigma : 0.0);
  out.detection_hole = seg.detection_hole;
  out.timing_ms["segmentation"] = Ms(t);

  out.sensor = seg.cell.noise;
  out.thresholds = seg.centre;
  StageTimes times;
  for (size_t h = 0; h < tray.holes.size(); ++h) {
    if (!scope.holes.empty() && !scope.holes[h]) {
      PartResult r;
      r.hole = tray.holes[h].hole;
      r.reason = "not perceived in this frame";
      out.parts.push_back(r);
      continue;
    }
    out.parts.push_back(FitHole(h, seg.holes[h], frame, tray, out.detections, seg.cell, seg.thresholds[h],
                                world_from_tray, &times));
  }
  t = Clock::now();
  out.obstacle_reach = ChooseGrasps(seg, frame, tray, reach, &out.parts);
  times.grasp += Ms(t);
  out.timing_ms["coarse"] = times.coarse;
  out.timing_ms["icp"] = times.icp;
  out.timing_ms["silhouette"] = times.silhouette;
  out.timing_ms["grasp"] = times.grasp;
  out.timing_ms["total"] = Ms(start);
  return out;
}

}  // namespace traytwin::perception

#include "perception/pipeline.h"

#include <Eigen/Eigenvalues>
#include <chrono>
#include <cmath>

#include "common/errors.h"
#include "common/lean.h"
#include "common/rng.h"
#include "perception/hole_volumes.h"
#include "perception/onnx_detector.h"
#include "perception/pipeline_internal.h"
#include "perception/segmentation.h"

namespace traytwin::perception {
const char* PosedByName(PosedBy p) {
  switch (p) {
    case PosedBy::kDepth:
      return "depth";
    case PosedBy::kDepthAndOutline:
      return "depth and outline";
    case PosedBy::kOutline:
      return "outline";
  }
  return "?";
}

const char* StatusName(PartStatus status) {
  switch (status) {
    case PartStatus::kOk:
      return "ok";
    case PartStatus::kNotFound:
      return "not found";
    case PartStatus::kTooFewPoints:
      return "too few points";
    case PartStatus::kRansacFailed:
      return "RANSAC failed";
    case PartStatus::kIcpDiverged:
      return "ICP diverged";
    case PartStatus::kFitTooPoor:
      return "fit too poor";
    case PartStatus::kDoesNotFit:
      return "does not fit the gripper";
    case PartStatus::kOutOfReach:
      return "out of reach";
    case PartStatus::kNoClearGrasp:
      return "no collision-free grasp";
    case PartStatus::kTrayNotFound:
      return "tray not found";
  }
  return "?";
}

Pipeline::Pipeline(PerceptionOptions options, PartModel part, GripperShape gripper, uint64_t seed)
    : options_(std::move(options)), part_(std::move(part)), gripper_(gripper), seed_(seed) {
  yaml::ThrowIfInvalid(options_.Validate(), "PerceptionOptions");
  const uint64_t cloud_seed =
      DeriveSeed(seed_, static_cast<uint64_t>(RngStream::kPerception), 1u << 20);
  ModelCloud cloud = part_.mesh ? SampleMesh(*part_.mesh, options_.icp.model_points, cloud_seed)
                                : SampleCylinder(part_.shape.radius, part_.shape.length,
                                                 options_.icp.model_points, cloud_seed);
  model_ =
      std::make_unique<ModelIndex>(std::move(cloud), part_.mesh || !options_.icp.exact_surface
                                                         ? std::nullopt
                                                         : std::optional<PartDims>(part_.shape));
  // uniform samples over the surface: each stands for area / count
  const double area =
      part_.mesh ? part_.mesh->Area()
                 : 2 * M_PI * part_.shape.radius * (part_.shape.length + part_.shape.radius);
  model_spacing_ = std::sqrt(area / std::max(1, options_.icp.model_points));
}

std::unique_ptr<Detector> MakeDetector(const DetectorOptions& options, const PartDims& part,
                                       const TrayPrior& tray, const GroundTruth* truth,
                                       uint64_t seed) {
  if (options.kind == DetectorKind::kClassical) {
    return MakeClassicalDetector(options.classical, part, tray.hole_depth);
  }
  if (options.kind == DetectorKind::kOnnx) return MakeOnnxDetector(options.onnx);
  if (!truth)
    throw InputError("gt.json", 0, "", "the oracle detector needs the frame's ground truth");
  return MakeOracleDetector(options.oracle, *truth, seed);
}

Pipeline::Segmentation Pipeline::Segment(const Frame& frame, const TrayPrior& tray,
                                         const std::vector<Detection>& detections,
                                         double tray_plane_sigma) const {
  const SegmentationOptions& so = options_.segmentation;
  const PartDims& part = part_.shape;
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
  for (size_t h = 0; h < tray.holes.size(); ++h)
    seg.thresholds.push_back(ResolveHoleThresholds(options_, seg.cell, h));

  const double max_lean = seg.cell.max_lean;
  cv::Rect roi = VirtualBoxesFootprint(frame, tray, part, so, max_lean);
  for (const Detection& d : detections) roi = roi.area() ? (roi | d.box) : d.box;
  const TrayPointImage points(frame, tray.X_WT, roi);
  seg.detection_hole = AssociateDetections(detections, points, frame, tray,
                                           std::max(0.0, part.length - tray.hole_depth),
                                           seg.centre.surface_clearance);
  if (so.grouping == GroupingKind::kVolumes) {
    seg.holes = SegmentByVolumes(frame, tray, part, max_lean, points, detections,
                                 seg.detection_hole, so, seg.thresholds);
    return seg;
  }
  seg.holes.reserve(tray.holes.size());
  for (size_t h = 0; h < tray.holes.size(); ++h) {
    seg.holes.push_back(SegmentHole(static_cast<int>(h), frame, tray, part, max_lean, points,
                                    detections, seg.detection_hole, so, seg.thresholds[h]));
  }
  return seg;
}

namespace {

// The larger standard deviation of a point's covariance across the vertical (`across`
// projects onto the horizontal plane).
double HorizontalSigma(const Eigen::Matrix3d& across, const Eigen::Matrix3d& covariance) {
  const Eigen::Matrix3d c = across * covariance * across;
  return std::sqrt(
      std::max(0.0, Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(c, Eigen::EigenvaluesOnly)
                        .eigenvalues()
                        .maxCoeff()));
}

// Every posed part is an obstacle to the others; any other hole's segment that holds as many
// points as a part must show to be found is one by its points (a part not posed, or whose
// points the hole's volume took from a neighbour leaning into it). `obstacle_of` gives each
// hole's index among the obstacles' parts, -1 for none.
GraspObstacles ObstaclesOf(const std::vector<PartResult>& all,
                           const std::vector<HoleSegment>& holes,
                           const std::vector<HoleThresholds>& thresholds, const PartDims& part,
                           const Eigen::Matrix3d& across, std::vector<int>* obstacle_of) {
  GraspObstacles around;
  obstacle_of->assign(all.size(), -1);
  for (size_t h = 0; h < all.size(); ++h) {
    const PartResult& r = all[h];
    if (r.status == PartStatus::kOk) {
      GraspObstacles::Part n;
      n.bottom_W = r.X_WP * Eigen::Vector3d(0, 0, -0.5 * part.length);
      n.top_W = r.X_WP * Eigen::Vector3d(0, 0, 0.5 * part.length);
      n.radius = part.radius;
      n.sigma =
          HorizontalSigma(across, UncertaintyAt(r.covariance, r.X_WP, n.top_W).point_covariance);
      (*obstacle_of)[h] = static_cast<int>(around.parts.size());
      around.parts.push_back(n);
    } else if (static_cast<int>(holes[h].points_W.size()) >= thresholds[h].min_found_points) {
      around.points_W.insert(around.points_W.end(), holes[h].points_W.begin(),
                             holes[h].points_W.end());
    }
  }
  return around;
}

// A part whose chosen grasp cannot be used: the status and reason that say why.
void RefuseGrasp(const GraspChoice& choice, bool jaw_clearance_derived, PartResult* res) {
  res->reason = choice.reason;
  if (!choice.grasp.fits) {
    res->status = PartStatus::kDoesNotFit;
    if (jaw_clearance_derived) {
      const double sigma_closing = res->uncertainty.SigmaAlong(choice.grasp.closing_W);
      res->reason += Format(" (the pose is uncertain by %.2f mm along the closing direction",
                            sigma_closing * 1e3) +
                     Format(": three of those and the pads' %.2f mm landing tolerance)",
                            kPadLandingTolerance * 1e3);
    }
  } else if (choice.clear > 0) {
    res->status = PartStatus::kOutOfReach;
  } else {
    res->status = PartStatus::kNoClearGrasp;
  }
}

}  // namespace

double Pipeline::ChooseGrasps(const Segmentation& seg, const Frame& frame, const TrayPrior& tray,
                              const ReachCheck& reach, std::vector<PartResult>* parts) const {
  const PartDims& part = part_.shape;
  const Eigen::Vector3d up = tray.X_WT.linear().col(2);
  const Eigen::Vector3d diagonal = tray.X_WT.linear() * Eigen::Vector3d(1, 1, 0).normalized();
  const Eigen::Matrix3d across = Eigen::Matrix3d::Identity() - up * up.transpose();
  std::vector<int> obstacle_of;
  GraspObstacles around =
      ObstaclesOf(*parts, seg.holes, seg.thresholds, part, across, &obstacle_of);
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
    const GraspSigma sigma = [&](const Eigen::Vector3d& p_W) {
      return HorizontalSigma(across, At(p_W).point_covariance);
    };
    around.self = obstacle_of[h];
    // a sample's noise: along its line of sight (the larger) and across it
    const double z = (g_W - camera).dot(optical_axis);
    around.point_sigma = std::hypot(seg.cell.noise.AxialSigma(z, frame.camera.intrinsics.fx),
                                    seg.cell.noise.LateralSigma(z, frame.camera.intrinsics.fx));
    const GraspChoice choice = ChooseGrasp(res.X_WP, part, gripper_, up, diagonal, options_.grasp,
                                           jaw_need, sigma, around, reach);
    obstacle_reach = std::max(obstacle_reach, choice.obstacle_reach);
    res.grasp = choice.grasp;
    res.uncertainty = At(choice.grasp.p_W);
    res.grasp_clearance = choice.jaw_clearance;
    res.neighbour_clearance = choice.clearance;
    res.neighbour_clearance_needed = choice.clearance_needed;
    res.grasp_candidates = choice.candidates;
    res.clear_grasps = choice.clear;
    if (!choice.feasible) RefuseGrasp(choice, JawClearanceIsDerived(options_), &res);
  }
  return obstacle_reach;
}

namespace {

// Every hole's part fails for the tray's reason; the poses are the ones given.
void ReportTrayNotFound(const Frame& given, const TrayPrior& given_tray, FrameResult* out) {
  for (const TrayHole& h : given_tray.holes) {
    PartResult r;
    r.hole = h.hole;
    r.status = PartStatus::kTrayNotFound;
    r.reason = "the tray was not found in the frame: " + out->tray_found.reason;
    out->parts.push_back(r);
  }
  out->X_WC = given.camera.X_WC;
  out->X_WT = given_tray.X_WT;
}

}  // namespace

FrameResult Pipeline::Run(const Frame& given, const TrayPrior& given_tray, const Detector& detector,
                          const ReachCheck& reach, const FrameScope& scope) const {
  TT_DEMAND(scope.holes.empty() || scope.holes.size() == given_tray.holes.size());
  const auto start = Clock::now();
  FrameResult out;
  for (const char* stage :
       {"tray", "detection", "segmentation", "coarse", "icp", "silhouette", "grasp", "total"}) {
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
    out.tray_found =
        scope.tray
            ? *scope.tray
            : LocaliseTray(given, given_tray,
                           ResolveSensor(options_.sensor, DepthNoise{}, given.camera.depth_scale),
                           options_.tray.localisation);
    out.timing_ms["tray"] = Ms(t);
    if (!out.tray_found.ok) {
      ReportTrayNotFound(given, given_tray, &out);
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
  const Segmentation seg =
      Segment(frame, tray, out.detections, out.localised ? out.tray_found.position_sigma : 0.0);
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
    out.parts.push_back(FitHole(h, seg.holes[h], frame, tray, out.detections, seg.cell,
                                seg.thresholds[h], world_from_tray, &times));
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

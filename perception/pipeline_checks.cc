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

// What Pipeline::FitHole asks of a pose: the outline's refinement, the outline alone where the
// depth has too few samples or disagrees with it, the bound on a fit's RMS error and the checks a
// pose passes.

namespace traytwin::perception {
namespace {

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

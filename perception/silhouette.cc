#include "perception/silhouette.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "perception/skew.h"

namespace traytwin::perception {
namespace {

constexpr int kRimPoints = 24;

// Pose perturbed by (rotation w about the top centre, translation t), world frame.
Eigen::Isometry3d Perturb(const Eigen::Isometry3d& X, const Eigen::Matrix<double, 6, 1>& d,
                          const Eigen::Vector3d& pivot) {
  Eigen::Isometry3d out = X;
  const double angle = d.head<3>().norm();
  const Eigen::Matrix3d R = angle > 0
                                ? Eigen::AngleAxisd(angle, d.head<3>() / angle).toRotationMatrix()
                                : Eigen::Matrix3d::Identity();
  out.linear() = R * X.linear();
  out.translation() = R * (X.translation() - pivot) + pivot + d.tail<3>();
  return out;
}

struct DepthPair {
  Eigen::Vector3d
      s_W;  // where the sample's surface point is expected (its selection shift removed)
  SurfacePoint m;
  double sqrt_w;
  double log_blend;  // log of the sample's variance over what it would be without the blend
};

// A residual of z standard deviations through Cauchy's robust loss, as a residual whose square
// is the loss.
double CauchyResidual(double z) {
  return std::copysign(kCauchy * std::sqrt(std::log1p(z * z / (kCauchy * kCauchy))), z);
}

}  // namespace

SilhouetteObservation ObserveSilhouette(const cv::Mat& mask, const cv::Rect& box) {
  SilhouetteObservation obs;
  if (mask.empty() || cv::countNonZero(mask) < 8) return obs;
  const int pad = 6;
  obs.roi = cv::Rect(box.x - pad, box.y - pad, box.width + 2 * pad, box.height + 2 * pad);
  cv::Mat m(obs.roi.size(), CV_8UC1, cv::Scalar(0));
  mask.copyTo(m(cv::Rect(pad, pad, box.width, box.height)));
  m = m != 0;
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(m.clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  if (contours.empty()) return obs;
  const auto& largest =
      *std::max_element(contours.begin(), contours.end(),
                        [](const auto& a, const auto& b) { return a.size() < b.size(); });
  for (const cv::Point& p : largest) obs.contour.emplace_back(p.x + obs.roi.x, p.y + obs.roi.y);
  obs.ok = obs.contour.size() >= 8;
  return obs;
}

bool OutlineFitsWorse(size_t contour_px, double rms_px, double rms_best_px, double sigma_px) {
  constexpr double kOutlineCorrelationPx = 2;
  constexpr double kChiSquare6ThreeSigma = 20.06;  // P(chi^2 with 6 dof > 20.06) = 0.27 %
  const double rise =
      static_cast<double>(contour_px) * (rms_px * rms_px - rms_best_px * rms_best_px);
  return rise / (sigma_px * sigma_px * kOutlineCorrelationPx) > kChiSquare6ThreeSigma;
}

namespace {

// The outline: the convex hull of the top rim and of the part's side down to where the tray
// hides it. Above the tray surface the whole side shows; below it, a point shows when the line
// of sight to it passes through the hole's opening (the play between part and hole lets the
// camera see a few millimetres down the near side).
void PredictOutline(const Eigen::Isometry3d& X_WP, const PartDims& part, const CameraInfo& camera,
                    const Eigen::Isometry3d& X_WT, const Eigen::Vector3d& hole_W,
                    double hole_radius, std::vector<cv::Point2f>* hull) {
  const Eigen::Isometry3d X_CW = camera.X_WC.inverse();
  const Eigen::Isometry3d X_TW = X_WT.inverse();
  const Eigen::Vector3d camera_T = X_TW * camera.X_WC.translation();
  const Eigen::Vector3d hole_T = X_TW * hole_W;
  const Eigen::Isometry3d X_TP = X_TW * X_WP;
  std::vector<cv::Point2f> pts;
  pts.reserve(4 * kRimPoints);
  auto add = [&](const Eigen::Vector3d& p_T) {
    const Eigen::Vector3d p_C = X_CW * (X_WT * p_T);
    if (p_C.z() <= 1e-6) return;
    const Eigen::Vector2d px = camera.intrinsics.Project(p_C);
    pts.emplace_back(static_cast<float>(px.x()), static_cast<float>(px.y()));
  };
  const double half = 0.5 * part.length;
  for (int i = 0; i < kRimPoints; ++i) {
    const double t = 2 * M_PI * i / kRimPoints;
    const Eigen::Vector2d rim(part.radius * std::cos(t), part.radius * std::sin(t));
    add(X_TP * Eigen::Vector3d(rim.x(), rim.y(), half));
    // down this side line from the top in millimetre steps, the lowest point still seen:
    // above the tray all of it, below where its sight line passes through the hole's opening.
    // Seen is monotonic down the line, so the last step seen is found by bisection.
    auto seen = [&](int k) {
      const Eigen::Vector3d p = X_TP * Eigen::Vector3d(rim.x(), rim.y(), half - k * 1e-3);
      if (p.z() >= 0) return true;
      const double s = camera_T.z() / (camera_T.z() - p.z());  // the sight line at z = 0
      const Eigen::Vector3d at = camera_T + s * (p - camera_T);
      return (at.head<2>() - hole_T.head<2>()).squaredNorm() <= hole_radius * hole_radius;
    };
    int lo = 0, hi = static_cast<int>(std::ceil(part.length / 1e-3)) - 1;  // lo seen
    if (seen(hi)) {
      lo = hi;
    } else {
      while (hi - lo > 1) {
        const int mid = (lo + hi) / 2;
        (seen(mid) ? lo : hi) = mid;
      }
    }
    const double lowest = half - lo * 1e-3;
    add(X_TP * Eigen::Vector3d(rim.x(), rim.y(), lowest));
  }
  hull->clear();
  if (pts.size() >= 3) cv::convexHull(pts, *hull);
}

// Distance of p from a convex polygon's boundary, positive inside, in one pass over its edges:
// p is inside when it lies on the same side of every edge.
double SignedDistance(const cv::Point2f& p, const std::vector<cv::Point2f>& hull) {
  float best2 = INFINITY;
  int left = 0, right = 0;
  for (size_t i = 0; i < hull.size(); ++i) {
    const cv::Point2f& a = hull[i];
    const cv::Point2f ab = hull[(i + 1) % hull.size()] - a, ap = p - a;
    const float len2 = ab.dot(ab);
    const float t = len2 > 0 ? std::clamp(ap.dot(ab) / len2, 0.0f, 1.0f) : 0.0f;
    const cv::Point2f off = ap - t * ab;
    best2 = std::min(best2, off.dot(off));
    const float cross = ab.x * ap.y - ab.y * ap.x;
    left += cross > 0;
    right += cross < 0;
  }
  const double d = std::sqrt(best2);
  return left == 0 || right == 0 ? d : -d;
}

}  // namespace

std::vector<cv::Point2f> PredictSilhouette(const Eigen::Isometry3d& X_WP, const PartDims& part,
                                           const CameraInfo& camera, const Eigen::Isometry3d& X_WT,
                                           const Eigen::Vector3d& hole_W, double hole_radius) {
  std::vector<cv::Point2f> hull;
  PredictOutline(X_WP, part, camera, X_WT, hole_W, hole_radius, &hull);
  return hull;
}

namespace {

// The refinement's least squares: the outline's pixels, the depth samples matched to the
// model at a pose (fixed for one step) and the bottom's anchor, each residual in standard
// deviations.
class OutlineProblem {
 public:
  explicit OutlineProblem(const SilhouetteInputs& in)
      : in_(in),
        inv_sigma_(1.0 / in.outline_sigma_px),
        max2_(in.max_correspondence * in.max_correspondence),
        hints_(in.points_W.size(), -1) {}

  const std::vector<DepthPair>& pairs() const { return pairs_; }
  /// The residuals of the last Jacobian, at its pose.
  const std::vector<double>& r0() const { return r0_; }

  void Residuals(const Eigen::Isometry3d& X, std::vector<double>* r) const {
    r->clear();
    std::vector<cv::Point2f> hull;
    PredictOutline(X, in_.part, in_.camera, in_.X_WT, in_.hole_W, in_.hole_radius, &hull);
    if (hull.size() < 3) return;
    // observed outline pixels onto the predicted outline: the centre of a boundary pixel lies
    // half a pixel inside the true outline; through Cauchy's robust loss, so pixels far off it
    // (a neighbour's shadow, a cut by the box) count little, while an outline the pose misses
    // by several pixels still pulls it back
    for (const cv::Point2f& o : in_.observed.contour) {
      const double z = inv_sigma_ * (SignedDistance(o, hull) - 0.5);
      r->push_back(CauchyResidual(z));
    }
    // depth points on the model, in their noise along the normal, through Cauchy's robust loss
    // (as ICP weighs them: a sample from behind the outline hardly counts)
    const Eigen::Isometry3d X_PW = X.inverse();
    for (const DepthPair& d : pairs_) {
      const Eigen::Vector3d q = X_PW * d.s_W;
      const double z = d.sqrt_w * (q - d.m.point).dot(d.m.normal);
      r->push_back(CauchyResidual(z));
    }
    // the bottom over the hole
    if (in_.anchor) {
      const Eigen::Vector3d a = in_.anchor->Residuals(X);
      r->insert(r->end(), {a.x(), a.y(), a.z(), in_.anchor->LeanResidual(X)});
    }
  }

  // Depth correspondences at a pose, fixed for one step; each search starts from the sample's
  // last match.
  void Match(const Eigen::Isometry3d& X) {
    pairs_.clear();
    const Eigen::Isometry3d X_PW = X.inverse();
    // where the matcher's window puts each sample's surface, at this pose, as ICP has it
    if (in_.sensor.blend) in_.sensor.blend->Offsets(X, in_.points_W, &blended_);
    for (size_t i = 0; i < in_.points_W.size(); ++i) {
      const Eigen::Vector3d b = in_.sensor.blend ? blended_[i] : Eigen::Vector3d::Zero();
      const Eigen::Vector3d s = in_.points_W[i] - b;
      double d2 = 0;
      SurfacePoint m;
      if (!in_.model.Nearest(X_PW * s, max2_, &hints_[i], &m, &d2)) continue;
      // weighted by the sensor's noise along the normal, as ICP weighs it
      const IcpSensor::Expectation e = in_.sensor.Expect(s, m, X, b);
      pairs_.push_back({s - e.offset_W, m, 1.0 / std::sqrt(e.normal_variance),
                        std::log(e.normal_variance / (e.normal_variance - e.blend_variance))});
    }
  }

  // The residuals at X (r0) and their numeric Jacobian for a turn about `pivot` and a shift.
  bool Jacobian(const Eigen::Isometry3d& X, const Eigen::Vector3d& pivot, Eigen::MatrixXd* J) {
    Residuals(X, &r0_);
    if (r0_.empty()) return false;
    J->resize(r0_.size(), 6);
    for (int k = 0; k < 6; ++k) {
      Eigen::Matrix<double, 6, 1> d = Eigen::Matrix<double, 6, 1>::Zero();
      d[k] = k < 3 ? 1e-4 : 1e-5;  // radians, metres
      Residuals(Perturb(X, d, pivot), &r1_);
      if (r1_.size() != r0_.size()) return false;
      for (size_t i = 0; i < r0_.size(); ++i) (*J)(i, k) = (r1_[i] - r0_[i]) / d[k];
    }
    return true;
  }

 private:
  const SilhouetteInputs& in_;
  const double inv_sigma_;
  const double max2_;
  std::vector<DepthPair> pairs_;
  std::vector<int> hints_;
  std::vector<Eigen::Vector3d> blended_;
  std::vector<double> r0_, r1_;
};

// The covariance at the end: residuals are in standard deviations, so J^T J is the
// information; widened by their robust spread where it exceeds 1. A turn about the pivot (the
// top) and a shift, moved to a motion about the part's origin. And the fit's cost.
void FinishRefinement(const SilhouetteInputs& in, OutlineProblem* problem,
                      SilhouetteRefinement* out) {
  Eigen::MatrixXd J;
  problem->Match(out->X_WP);
  const Eigen::Vector3d pivot = out->X_WP * Eigen::Vector3d(0, 0, 0.5 * in.part.length);
  if (!problem->Jacobian(out->X_WP, pivot, &J)) return;
  const std::vector<double>& r0 = problem->r0();
  const std::vector<DepthPair>& pairs = problem->pairs();
  double sum2 = 0, weight = 0;
  for (double x : r0) sum2 += x * x;
  for (const DepthPair& d : pairs) weight += d.sqrt_w;
  const double gate = pairs.empty() ? 3 * kCauchy : in.max_correspondence * weight / pairs.size();
  const double unmatched = double(in.points_W.size() - pairs.size());
  // the variances depend on the pose (a pose that puts more of the tray in the samples'
  // windows widens their blend): the likelihood's log-variance term keeps such a pose from
  // winning by the doubt it casts on its own samples
  double log_variance = 0;
  for (const DepthPair& d : pairs) log_variance += d.log_blend;
  out->cost = sum2 + log_variance +
              unmatched * kCauchy * kCauchy * std::log1p(gate * gate / (kCauchy * kCauchy));
  Eigen::Matrix<double, 6, 6> cov = InvertInformation(J.transpose() * J);
  cov *= std::max(1.0, std::pow(RobustSpread(r0), 2));
  Eigen::Matrix<double, 6, 6> T = Eigen::Matrix<double, 6, 6>::Identity();
  T.bottomLeftCorner<3, 3>() = -Skew(out->X_WP.translation() - pivot);
  out->covariance = T * cov * T.transpose();
}

}  // namespace

SilhouetteRefinement RefineWithSilhouette(const Eigen::Isometry3d& X_WP_start,
                                          const SilhouetteInputs& in, int iterations) {
  SilhouetteRefinement out;
  out.X_WP = X_WP_start;
  OutlineProblem problem(in);
  std::vector<double> r1;
  Eigen::MatrixXd J;
  for (int it = 0; it < iterations; ++it) {
    problem.Match(out.X_WP);
    const Eigen::Vector3d pivot = out.X_WP * Eigen::Vector3d(0, 0, 0.5 * in.part.length);
    if (!problem.Jacobian(out.X_WP, pivot, &J)) break;
    const std::vector<double>& r0 = problem.r0();
    const Eigen::Map<const Eigen::VectorXd> r(r0.data(), r0.size());
    Eigen::Matrix<double, 6, 6> A = J.transpose() * J;
    // rotation about the part's own axis is not observable: damp it, and every step a little
    A.diagonal().array() += 1e-6 * A.trace() / 6;
    Eigen::Matrix<double, 6, 1> step = A.ldlt().solve(-J.transpose() * r);
    if (!step.allFinite()) break;
    // a step that raises the cost (the outline's pixels change sides of the predicted hull, a
    // robust residual bends) is halved, up to a sixteenth, before the refinement stops
    const double before = r.squaredNorm();
    Eigen::Isometry3d next = out.X_WP;
    bool lower = false;
    for (int half = 0; half < 5 && !lower; ++half) {
      if (half > 0) step *= 0.5;
      next = Perturb(out.X_WP, step, pivot);
      problem.Residuals(next, &r1);
      double after = 0;
      for (double x : r1) after += x * x;
      lower = !r1.empty() && r1.size() == r0.size() && after <= before;
    }
    if (!lower) break;
    out.X_WP = next;
    out.iterations = it + 1;
    if (step.head<3>().norm() < 1e-5 && step.tail<3>().norm() < 1e-6) break;
  }
  FinishRefinement(in, &problem, &out);
  // report the outline agreement alone
  const std::vector<cv::Point2f> hull =
      PredictSilhouette(out.X_WP, in.part, in.camera, in.X_WT, in.hole_W, in.hole_radius);
  double sum = 0;
  for (const cv::Point2f& o : in.observed.contour)
    sum += std::pow(cv::pointPolygonTest(hull, o, true), 2);
  out.outline_rms_px =
      in.observed.contour.empty() ? 0 : std::sqrt(sum / in.observed.contour.size());
  return out;
}

}  // namespace traytwin::perception

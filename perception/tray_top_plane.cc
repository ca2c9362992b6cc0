// The tray's top face as a plane from depth points: RANSAC, then least squares weighted by the
// sensor's noise along the plane's normal.

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "common/rng.h"
#include "perception/tray_localisation_internal.h"

namespace traytwin::perception::tray_internal {
namespace {

// RANSAC scores each candidate on at most this many points: the relative standard error of its
// inlier count is then under 3 % for a plane holding a third of them.
constexpr size_t kScoredPoints = 2000;

struct Plane {
  Eigen::Vector3d normal;
  double offset;
};

// Weighted least-squares plane (the smallest principal direction of the weighted scatter) of
// the points within `inlier_sigmas` of `plane`; normal turned toward the camera. `tilt_sigma`:
// the standard deviation of its normal's direction that the points' scatter about it leaves,
// sqrt(l0 / (n l1)) for the scatter's smallest eigenvalue l0 (across the plane) and the next
// l1 (its narrower extent along it).
bool RefinePlane(const std::vector<DepthPoint>& points, double inlier_sigmas, Plane* plane,
                 int* inliers, double* tilt_sigma) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d outer = Eigen::Matrix3d::Zero();
  double total = 0;
  int n = 0;
  for (const DepthPoint& p : points) {
    const Eigen::Vector3d x = p.p_C.cast<double>();
    const double sigma = NormalSigma(p, plane->normal);
    if (std::abs(plane->normal.dot(x) - plane->offset) > inlier_sigmas * sigma) continue;
    const double w = 1 / (sigma * sigma);
    sum += w * x;
    outer += w * x * x.transpose();
    total += w;
    ++n;
  }
  *inliers = n;
  if (n < 3) return false;
  const Eigen::Vector3d centre = sum / total;
  const Eigen::Matrix3d scatter = outer / total - centre * centre.transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(scatter);
  Eigen::Vector3d normal = eig.eigenvectors().col(0);
  if (normal.dot(centre) > 0) normal = -normal;
  plane->normal = normal;
  plane->offset = normal.dot(centre);
  const Eigen::Vector3d l = eig.eigenvalues().cwiseMax(0.0);
  *tilt_sigma = l(1) > 0 ? std::sqrt(l(0) / (n * l(1))) : M_PI;
  return true;
}

}  // namespace

double Median(std::vector<double>* values) {
  if (values->empty()) return 0;
  auto mid = values->begin() + values->size() / 2;
  std::nth_element(values->begin(), mid, values->end());
  return *mid;
}

std::vector<DepthPoint> CollectPoints(const Frame& frame, const DepthNoise& noise, cv::Rect roi,
                                      int stride) {
  roi &= cv::Rect(0, 0, frame.depth.cols, frame.depth.rows);
  const CameraIntrinsics& k = frame.camera.intrinsics;
  std::vector<DepthPoint> points;
  if (roi.area() <= 0) return points;
  points.reserve(roi.area() / (stride * stride) + 1);
  for (int v = roi.y; v < roi.y + roi.height; v += stride) {
    const uint16_t* d = frame.depth.ptr<uint16_t>(v);
    for (int u = roi.x; u < roi.x + roi.width; u += stride) {
      if (d[u] == 0) continue;
      const double z = d[u] * frame.camera.depth_scale;
      points.push_back({k.BackProject(u, v, z).cast<float>(),
                        static_cast<float>(noise.AxialSigma(z, k.fx)), u, v});
    }
  }
  return points;
}

TopPlane FitTopPlane(const std::vector<DepthPoint>& points, const Eigen::Vector3d& normal_guess,
                     double max_tilt, double share, const TrayLocalisationOptions& options) {
  TopPlane out;
  if (points.size() < 3) return out;
  // a regular subset to score on, and each point's inlier distance along the guessed normal
  const size_t step = std::max<size_t>(1, points.size() / kScoredPoints);
  std::vector<Eigen::Vector3d> scored;
  std::vector<double> reach;
  for (size_t i = 0; i < points.size(); i += step) {
    scored.push_back(points[i].p_C.cast<double>());
    reach.push_back(options.inlier_sigmas * NormalSigma(points[i], normal_guess));
  }
  const double all_inliers = std::pow(std::clamp(share, 0.01, 1.0), 3);
  const int iterations = static_cast<int>(std::clamp(
      std::ceil(std::log(1 - options.ransac_confidence) / std::log(1 - all_inliers)), 1.0, 5000.0));
  Rng rng(DeriveSeed(0, static_cast<uint64_t>(RngStream::kPerception)));
  Plane best{normal_guess, 0};
  int best_count = -1;
  const int n = static_cast<int>(scored.size());
  for (int it = 0; it < iterations; ++it) {
    const int ia = rng.UniformInt(n);
    const int ib = rng.UniformInt(n);
    const int ic = rng.UniformInt(n);
    const Eigen::Vector3d &a = scored[ia], &b = scored[ib], &c = scored[ic];
    Eigen::Vector3d normal = (b - a).cross(c - a);
    const double twice_area = normal.norm();
    if (twice_area < 1e-12) continue;
    normal.normalize();
    if (normal.dot(normal_guess) < 0) normal = -normal;
    // the noise alone turns a sample's plane: a corner moved by its inlier reach along the
    // normal tilts it by that over the corner's height above the opposite side (twice the area
    // over that side), so a sample of the true face may lean this much more than the face
    const double noise_tilt =
        (reach[ia] * (c - b).norm() + reach[ib] * (a - c).norm() + reach[ic] * (b - a).norm()) /
        twice_area;
    if (normal.dot(normal_guess) < std::cos(std::min(max_tilt + noise_tilt, M_PI / 2))) continue;
    const double offset = normal.dot(a);
    int count = 0;
    for (int i = 0; i < n; ++i) count += std::abs(normal.dot(scored[i]) - offset) <= reach[i];
    if (count > best_count) {
      best_count = count;
      best = {normal, offset};
    }
  }
  if (best_count < 3) return out;
  // least squares twice: the second pass takes the inliers of the refined plane
  double tilt_sigma = 0;
  for (int pass = 0; pass < 2; ++pass) {
    if (!RefinePlane(points, options.inlier_sigmas, &best, &out.inliers, &tilt_sigma)) return out;
  }
  // within the tilt searched and what the noise leaves unknown of the fitted normal
  const double tolerance = max_tilt + options.inlier_sigmas * tilt_sigma;
  if (best.normal.dot(normal_guess) < std::cos(std::min(tolerance, M_PI / 2))) return out;
  out.ok = true;
  out.normal = best.normal;
  out.offset = best.offset;
  return out;
}

}  // namespace traytwin::perception::tray_internal

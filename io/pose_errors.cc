#include "io/pose_errors.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace traytwin::io {
namespace {

// min over symmetries s of max over points i of distance2(s, i), exact without measuring every
// point under every symmetry: the largest distance over every 32nd point is a lower bound of a
// symmetry's; symmetries are measured over all points in the order of that bound, until the
// bound of the next cannot beat the best found.
template <typename Distance2>
double MinMax(int symmetries, size_t points, const Distance2& distance2) {
  auto worst = [&](int s, size_t stride, double enough) {
    double w = 0;
    for (size_t i = 0; i < points && w < enough; i += stride) w = std::max(w, distance2(s, i));
    return w;
  };
  std::vector<std::pair<double, int>> bounds(symmetries);
  for (int s = 0; s < symmetries; ++s) bounds[s] = {worst(s, 32, INFINITY), s};
  std::sort(bounds.begin(), bounds.end());
  double best = INFINITY;
  for (const auto& [bound, s] : bounds) {
    if (bound >= best) break;
    // stopped once it reaches the best: it cannot be the minimum then
    best = std::min(best, worst(s, 1, best));
  }
  return best;
}

}  // namespace

std::vector<Eigen::Isometry3d> AxisSymmetries() {
  const int steps = static_cast<int>(std::ceil(M_PI / kBopMaxSymmetryStep));
  std::vector<Eigen::Isometry3d> out(steps, Eigen::Isometry3d::Identity());
  for (int k = 0; k < steps; ++k) {
    out[k].linear() = Eigen::AngleAxisd(k * 2 * M_PI / steps, Eigen::Vector3d::UnitZ()).matrix();
  }
  return out;
}

double Mssd(const std::vector<Eigen::Vector3d>& points, const Eigen::Isometry3d& X_est,
            const Eigen::Isometry3d& X_true, const std::vector<Eigen::Isometry3d>& symmetries) {
  std::vector<Eigen::Vector3d> est(points.size());
  for (size_t i = 0; i < points.size(); ++i) est[i] = X_est * points[i];
  std::vector<Eigen::Isometry3d> truth(symmetries.size());
  for (size_t s = 0; s < symmetries.size(); ++s) truth[s] = X_true * symmetries[s];
  const int count = static_cast<int>(symmetries.size());
  return std::sqrt(MinMax(count, points.size(), [&](int s, size_t i) {
    return (est[i] - truth[s] * points[i]).squaredNorm();
  }));
}

double Mspd(const std::vector<Eigen::Vector3d>& points, const perception::CameraIntrinsics& K,
            const Eigen::Isometry3d& X_CP_est, const Eigen::Isometry3d& X_CP_true,
            const std::vector<Eigen::Isometry3d>& symmetries) {
  std::vector<Eigen::Vector2d> est(points.size());
  for (size_t i = 0; i < points.size(); ++i) est[i] = K.Project(X_CP_est * points[i]);
  std::vector<Eigen::Isometry3d> truth(symmetries.size());
  for (size_t s = 0; s < symmetries.size(); ++s) truth[s] = X_CP_true * symmetries[s];
  const int count = static_cast<int>(symmetries.size());
  return std::sqrt(MinMax(count, points.size(), [&](int s, size_t i) {
    return (est[i] - K.Project(truth[s] * points[i])).squaredNorm();
  }));
}

}  // namespace traytwin::io

#include "perception/shape_fit.h"

#include <cmath>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

namespace traytwin::perception {
namespace {

// Two unit vectors completing `d` (unit) to an orthonormal basis.
void Complete(const Eigen::Vector3d& d, Eigen::Vector3d* u, Eigen::Vector3d* v) {
  *u = (std::fabs(d.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY()).cross(d).normalized();
  *v = d.cross(*u);
}

}  // namespace

void PrincipalAxis(const std::vector<Eigen::Vector3d>& points, Eigen::Vector3d* centroid,
                   Eigen::Vector3d* direction) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : points) c += p;
  c /= std::max<size_t>(1, points.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : points) cov += (p - c) * (p - c).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  *centroid = c;
  *direction = eig.eigenvectors().col(2);
}

LineFit FitLineRansac(const std::vector<Eigen::Vector3d>& points, double inlier, int iterations,
                      Rng& rng) {
  LineFit fit;
  const size_t n = points.size();
  if (n < 2) return fit;
  const double inlier2 = inlier * inlier;
  int best = -1;
  Eigen::Vector3d best_p, best_d;
  for (int it = 0; it < iterations; ++it) {
    const size_t i = rng.UniformInt(n), j = rng.UniformInt(n);
    const Eigen::Vector3d d = points[j] - points[i];
    if (i == j || d.squaredNorm() < 1e-12) continue;
    const Eigen::Vector3d dir = d.normalized();
    int count = 0;
    for (const auto& p : points) {
      const Eigen::Vector3d r = p - points[i];
      count += (r - r.dot(dir) * dir).squaredNorm() < inlier2;
    }
    if (count > best) {
      best = count;
      best_p = points[i];
      best_d = dir;
    }
  }
  if (best < 2) return fit;
  std::vector<Eigen::Vector3d> in;
  for (const auto& p : points) {
    const Eigen::Vector3d r = p - best_p;
    if ((r - r.dot(best_d) * best_d).squaredNorm() < inlier2) in.push_back(p);
  }
  PrincipalAxis(in, &fit.point, &fit.direction);
  if (fit.direction.dot(best_d) < 0) fit.direction = -fit.direction;
  fit.inliers = static_cast<int>(in.size());
  fit.ok = true;
  return fit;
}

PlaneFit FitPlaneParallelRansac(const std::vector<Eigen::Vector3d>& points,
                                const Eigen::Vector3d& direction, double inlier, int iterations,
                                Rng& rng) {
  PlaneFit fit;
  const size_t n = points.size();
  if (n < 3) return fit;
  int best = -1;
  Eigen::Vector3d best_n;
  double best_off = 0;
  for (int it = 0; it < iterations; ++it) {
    const size_t i = rng.UniformInt(n), j = rng.UniformInt(n);
    const Eigen::Vector3d c = (points[j] - points[i]).cross(direction);
    if (i == j || c.squaredNorm() < 1e-12) continue;
    const Eigen::Vector3d normal = c.normalized();
    const double off = normal.dot(points[i]);
    int count = 0;
    for (const auto& p : points) count += std::fabs(normal.dot(p) - off) < inlier;
    if (count > best) {
      best = count;
      best_n = normal;
      best_off = off;
    }
  }
  if (best < 3) return fit;
  // least squares within the planes that contain `direction`: a 2D line fit across it
  Eigen::Vector3d u, v;
  Complete(direction, &u, &v);
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  std::vector<Eigen::Vector2d> in;
  for (const auto& p : points) {
    if (std::fabs(best_n.dot(p) - best_off) < inlier) in.emplace_back(u.dot(p), v.dot(p));
  }
  for (const auto& q : in) mean += q;
  mean /= static_cast<double>(in.size());
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (const auto& q : in) cov += (q - mean) * (q - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
  const Eigen::Vector2d n2 = eig.eigenvectors().col(0);  // least variance: the normal
  fit.normal = (n2.x() * u + n2.y() * v).normalized();
  if (fit.normal.dot(best_n) < 0) fit.normal = -fit.normal;
  fit.offset = fit.normal.dot(mean.x() * u + mean.y() * v);
  fit.inliers = static_cast<int>(in.size());
  fit.ok = true;
  return fit;
}

Eigen::Vector3d FitCylinderAxisPoint(const std::vector<Eigen::Vector3d>& points,
                                     const Eigen::Vector3d& direction, double radius,
                                     const Eigen::Vector3d& guess) {
  Eigen::Vector3d u, v;
  Complete(direction, &u, &v);
  Eigen::Vector2d c(u.dot(guess), v.dot(guess));
  for (int it = 0; it < 10; ++it) {
    Eigen::Matrix2d JtJ = Eigen::Matrix2d::Zero();
    Eigen::Vector2d Jtr = Eigen::Vector2d::Zero();
    for (const auto& p : points) {
      const Eigen::Vector2d q(u.dot(p), v.dot(p));
      const Eigen::Vector2d d = q - c;
      const double len = d.norm();
      if (len < 1e-9) continue;
      const Eigen::Vector2d J = -d / len;  // d(len - radius)/dc
      JtJ += J * J.transpose();
      Jtr += J * (len - radius);
    }
    const Eigen::Vector2d step = (JtJ + 1e-12 * Eigen::Matrix2d::Identity()).ldlt().solve(-Jtr);
    c += step;
    if (step.norm() < 1e-7) break;
  }
  const double along = direction.dot(guess);
  return c.x() * u + c.y() * v + along * direction;
}

}  // namespace traytwin::perception

#include "perception/shape_fit.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <cmath>

namespace traytwin::perception {
namespace {

// Two unit vectors completing `d` (unit) to an orthonormal basis.
void Complete(const Eigen::Vector3d& d, Eigen::Vector3d* u, Eigen::Vector3d* v) {
  *u = (std::fabs(d.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY())
           .cross(d)
           .normalized();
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
  // refine: the principal direction of the inliers, and the inliers of that line, a few times
  Eigen::Vector3d p0 = best_p, d0 = best_d;
  std::vector<Eigen::Vector3d> in;
  for (int round = 0; round < 5; ++round) {
    in.clear();
    for (const auto& p : points) {
      const Eigen::Vector3d r = p - p0;
      if ((r - r.dot(d0) * d0).squaredNorm() < inlier2) in.push_back(p);
    }
    if (in.size() < 2) break;
    Eigen::Vector3d c, d;
    PrincipalAxis(in, &c, &d);
    if (d.dot(d0) < 0) d = -d;
    const bool settled = (c - p0).norm() < 1e-7 && (d - d0).norm() < 1e-7;
    p0 = c;
    d0 = d;
    if (settled) break;
  }
  fit.point = p0;
  fit.direction = d0;
  fit.inliers = static_cast<int>(in.size());
  fit.ok = in.size() >= 2;
  return fit;
}

PlaneFit FitPlaneParallelRansac(const std::vector<Eigen::Vector3d>& points,
                                const Eigen::Vector3d& direction, double inlier, int iterations,
                                Rng& rng) {
  PlaneFit fit;
  const size_t n = points.size();
  if (n < 3) return fit;
  int best = -1;
  Eigen::Vector3d best_n = Eigen::Vector3d::UnitZ();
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

CylinderAxis FitCylinderAxis(const std::vector<Eigen::Vector3d>& points, double radius,
                             const Eigen::Vector3d& direction_guess,
                             const Eigen::Vector3d& point_guess) {
  CylinderAxis out;
  if (points.size() < 5) return out;
  Eigen::Vector3d d = direction_guess.normalized(), p = point_guess;
  auto residuals = [&](const Eigen::Vector3d& dir, const Eigen::Vector3d& at, Eigen::VectorXd* r) {
    r->resize(points.size());
    for (size_t i = 0; i < points.size(); ++i)
      (*r)[i] = (points[i] - at).cross(dir).norm() - radius;
  };
  Eigen::VectorXd r0, r1;
  for (int it = 0; it < 20; ++it) {
    Eigen::Vector3d u, v;
    Complete(d, &u, &v);
    // parameters: tilt of the direction toward u and v, shift of the point along u and v
    auto apply = [&](const Eigen::Vector4d& x, Eigen::Vector3d* dir, Eigen::Vector3d* at) {
      *dir = (d + x[0] * u + x[1] * v).normalized();
      *at = p + x[2] * u + x[3] * v;
    };
    residuals(d, p, &r0);
    Eigen::MatrixXd J(points.size(), 4);
    for (int k = 0; k < 4; ++k) {
      Eigen::Vector4d x = Eigen::Vector4d::Zero();
      x[k] = k < 2 ? 1e-6 : 1e-8;
      Eigen::Vector3d dir, at;
      apply(x, &dir, &at);
      residuals(dir, at, &r1);
      J.col(k) = (r1 - r0) / x[k];
    }
    Eigen::Matrix4d A = J.transpose() * J;
    A.diagonal().array() += 1e-9 * (A.trace() / 4 + 1e-12);
    const Eigen::Vector4d step = A.ldlt().solve(-J.transpose() * r0);
    if (!step.allFinite()) return out;
    Eigen::Vector3d dir, at;
    apply(step, &dir, &at);
    residuals(dir, at, &r1);
    if (r1.squaredNorm() > r0.squaredNorm()) break;
    d = dir;
    p = at;
    if (step.head<2>().norm() < 1e-9 && step.tail<2>().norm() < 1e-9) break;
  }
  residuals(d, p, &r0);
  out.ok = true;
  out.direction = d;
  out.point = p;
  out.rms = std::sqrt(r0.squaredNorm() / points.size());
  return out;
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

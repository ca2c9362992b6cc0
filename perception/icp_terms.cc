#include "perception/icp.h"

// What ICP and the outline's refinement share beside the alignment itself (icp.cc): the
// sensor's expectation of a sample, the model's nearest-point search, the robust spread and the
// information's inverse, a grasp point's uncertainty and the hole's anchor.

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

#include "perception/skew.h"

namespace traytwin::perception {

double IcpSensor::RaySigma(const Eigen::Vector3d& p_W) const {
  const Eigen::Vector3d ray = p_W - camera_W;
  const double z = std::max(1e-6, ray.dot(optical_axis_W));
  return noise.AxialSigma(z, fx) * ray.norm() / z;
}

Eigen::Vector3d IcpSensor::SelectionShift(const Eigen::Vector3d& p_W,
                                          const Eigen::Vector3d& m_W) const {
  if (!(clearance > 0)) return Eigen::Vector3d::Zero();
  const Eigen::Vector3d toward = (camera_W - p_W).normalized();
  const double sigma = RaySigma(p_W);
  const double sigma_h = sigma * std::fabs(toward.dot(up_W));
  if (!(sigma_h > 0)) return Eigen::Vector3d::Zero();
  const double a = (clearance - (up_W.dot(m_W) - top_height)) / sigma_h;
  if (a < -6) return Eigen::Vector3d::Zero();
  // the inverse Mills ratio phi(a) / (1 - Phi(a)), its asymptote where the tail underflows
  const double tail = 0.5 * std::erfc(a / std::sqrt(2.0));
  const double lambda = a > 8 ? a + 1 / a : std::exp(-0.5 * a * a) / std::sqrt(2 * M_PI) / tail;
  return sigma * lambda * toward;
}

Eigen::Vector3d IcpSensor::CurvatureShift(const Eigen::Vector3d& p_W,
                                          const Eigen::Vector3d& normal_W,
                                          const Eigen::Vector3d& bend_W) const {
  const double curvature = bend_W.norm();
  if (!(curvature > 0)) return Eigen::Vector3d::Zero();
  const Eigen::Vector3d ray = (p_W - camera_W).normalized();
  const double c = ray.dot(bend_W / curvature);
  const double sigma = RaySigma(p_W);
  const double lateral = lateral_sigma_px * (p_W - camera_W).norm() / fx;
  const double across2 = sigma * sigma * c * c + lateral * lateral * (1 - c * c);
  // a sample `across` off the normal line of a circle of radius R lies sqrt(R^2 + across^2) - R
  // outside it: across^2 / (2 R) while small, no more than `across` when large
  const double radius = 1 / curvature;
  return (std::sqrt(radius * radius + across2) - radius) * normal_W;
}

IcpSensor::Expectation IcpSensor::Expect(const Eigen::Vector3d& p_W, const SurfacePoint& m,
                                         const Eigen::Isometry3d& X_WP,
                                         const Eigen::Vector3d& blend_W) const {
  const Eigen::Vector3d n_W = X_WP.linear() * m.normal;
  const Eigen::Vector3d bent = CurvatureShift(p_W, n_W, X_WP.linear() * m.bend);
  const Eigen::Vector3d ray = p_W - camera_W;
  const double range = ray.norm();
  const double depth = RaySigma(p_W);
  const double lateral = lateral_sigma_px * range / fx;
  const double c = n_W.dot(ray) / range;
  Expectation e;
  e.offset_W = SelectionShift(p_W, X_WP * m.point + blend_W) + bent;
  // the window's weighting by texture (where the dots fall) is unknown: the blend it gives lies
  // anywhere from none to twice the even weighting's, a spread of blend / sqrt(3), and the
  // samples whose windows share those dots share that error (blend_share)
  const double blend = blend_W.squaredNorm() / 3 * blend_share;
  e.normal_variance = lateral * lateral +
                      (depth * depth * noise_share - lateral * lateral + blend) * c * c +
                      bent.squaredNorm();
  e.blend_variance = blend * c * c;
  return e;
}

bool ModelIndex::Nearest(const Eigen::Vector3d& q, double max_dist2, int* hint, SurfacePoint* out,
                         double* dist2) const {
  if (!cylinder) {
    const int m = tree.NearestFrom(hint ? *hint : -1, q, dist2, max_dist2);
    if (hint) *hint = m;
    if (m < 0) return false;
    out->point = model.points[m];
    out->normal = model.normals[m];
    out->bend = model.bend.empty() ? Eigen::Vector3d::Zero() : model.bend[m];
    return true;
  }
  // the closed cylinder: the nearer of the side (at the point's height, held to the ends) and
  // the cap on its side (the point's position held within the rim)
  const double r = cylinder->radius, h = 0.5 * cylinder->length;
  const double rho = q.head<2>().norm();
  const Eigen::Vector2d dir =
      rho > 1e-12 ? Eigen::Vector2d(q.head<2>() / rho) : Eigen::Vector2d(1, 0);
  const Eigen::Vector3d side(r * dir.x(), r * dir.y(), std::clamp(q.z(), -h, h));
  const double end = q.z() >= 0 ? 1.0 : -1.0;
  const double in = std::min(rho, r);
  const Eigen::Vector3d cap(in * dir.x(), in * dir.y(), end * h);
  const double d_side = (q - side).squaredNorm(), d_cap = (q - cap).squaredNorm();
  if (rho > r && std::fabs(q.z()) > h) {
    // beyond the rim on both counts: the rim is nearest, and the residual is the whole offset
    out->point = side;
    out->normal = (q - side).normalized();
    out->bend = Eigen::Vector3d::Zero();
    *dist2 = d_side;
  } else if (d_side < d_cap) {
    out->point = side;
    out->normal = Eigen::Vector3d(dir.x(), dir.y(), 0);
    out->bend = Eigen::Vector3d(-dir.y(), dir.x(), 0) / r;
    *dist2 = d_side;
  } else {
    out->point = cap;
    out->normal = Eigen::Vector3d(0, 0, end);
    out->bend = Eigen::Vector3d::Zero();
    *dist2 = d_cap;
  }
  return *dist2 <= max_dist2;
}

double RobustSpread(std::vector<double> z) {
  if (z.empty()) return 0;
  for (double& x : z) x = std::fabs(x);
  const size_t mid = z.size() / 2;
  std::nth_element(z.begin(), z.begin() + mid, z.end());
  return 1.4826 * z[mid];
}

Eigen::Matrix<double, 6, 6> InvertInformation(const Eigen::Matrix<double, 6, 6>& information) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(
      0.5 * (information + information.transpose()));
  const double largest = eig.eigenvalues().maxCoeff();
  Eigen::Matrix<double, 6, 6> cov = Eigen::Matrix<double, 6, 6>::Zero();
  if (!(largest > 0)) return cov;
  for (int i = 0; i < 6; ++i) {
    const double l = eig.eigenvalues()[i];
    if (l > 1e-10 * largest)
      cov += eig.eigenvectors().col(i) * eig.eigenvectors().col(i).transpose() / l;
  }
  return cov;
}

double GraspUncertainty::SigmaAlong(const Eigen::Vector3d& direction) const {
  return std::sqrt(std::max(0.0, direction.dot(point_covariance * direction)));
}

GraspUncertainty UncertaintyAt(const PoseCovariance& covariance, const Eigen::Isometry3d& X_WP,
                               const Eigen::Vector3d& point_W) {
  // a motion (w, t) about the origin o moves p by w x (p - o) + t and the axis a by w x a
  Eigen::Matrix<double, 3, 6> Jp;
  Jp << -Skew(point_W - X_WP.translation()), Eigen::Matrix3d::Identity();
  Eigen::Matrix<double, 3, 6> Ja = Eigen::Matrix<double, 3, 6>::Zero();
  Ja.leftCols<3>() = -Skew(X_WP.linear().col(2));
  GraspUncertainty u;
  u.point_covariance = Jp * covariance * Jp.transpose();
  const Eigen::Matrix3d axis = Ja * covariance * Ja.transpose();
  u.axis_sigma = std::sqrt(
      std::max(0.0, Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(axis).eigenvalues().maxCoeff()));
  return u;
}

double IcpAnchor::LeanResidual(const Eigen::Isometry3d& X_WP) const {
  const double lean = std::acos(std::min(1.0, std::fabs(X_WP.linear().col(2).dot(up_W))));
  return std::max(0.0, lean - max_lean) / lean_sigma;
}

Eigen::Vector3d IcpAnchor::Residuals(const Eigen::Isometry3d& X_WP) const {
  const Eigen::Vector3d d = X_WP * p_P - target_W;
  const Eigen::Vector3d e1 = up_W.unitOrthogonal(), e2 = up_W.cross(e1);
  return {d.dot(e1) / sigma, d.dot(e2) / sigma, d.dot(up_W) / vertical_sigma};
}

}  // namespace traytwin::perception

#include "perception/coarse_pose.h"

#include <algorithm>
#include <cmath>

namespace traytwin::perception {

Eigen::Isometry3d PaperFrame(const Eigen::Vector3d& axis, const Eigen::Vector3d& plane_normal,
                             const Eigen::Vector3d& origin) {
  const Eigen::Vector3d z_prime = plane_normal.normalized();
  const Eigen::Vector3d y_prime = z_prime.cross(axis).normalized();
  const Eigen::Vector3d x_prime = y_prime.cross(z_prime);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear().col(0) = y_prime;
  X.linear().col(1) = z_prime;
  X.linear().col(2) = x_prime;
  X.translation() = origin;
  return X;
}

void CentreOnPart(const std::vector<Eigen::Vector3d>& segment_W, const Eigen::Vector3d& up_W,
                  const Eigen::Vector3d& normal, const PartDims& part, bool fit_cylinder,
                  Eigen::Vector3d* axis_io, Eigen::Vector3d* origin_io) {
  Eigen::Vector3d& axis = *axis_io;
  const Eigen::Vector3d centroid = *origin_io;
  // the top: the median of the highest third of the points along the axis
  std::vector<double> along;
  along.reserve(segment_W.size());
  for (const auto& p : segment_W) along.push_back(axis.dot(p - centroid));
  std::vector<double> sorted = along;
  const size_t k = sorted.size() - 1 - sorted.size() / 6;
  std::nth_element(sorted.begin(), sorted.begin() + k, sorted.end());
  const double top = sorted[k];
  // the side: points clearly below the top face; the axis lies a radius behind them
  std::vector<Eigen::Vector3d> side;
  for (size_t i = 0; i < segment_W.size(); ++i) {
    if (along[i] < top - 2e-3) side.push_back(segment_W[i]);
  }
  Eigen::Vector3d on_axis = centroid - (2 / M_PI) * part.radius * normal;
  if (side.size() >= 8) on_axis = FitCylinderAxisPoint(side, axis, part.radius, on_axis);
  if (fit_cylinder && side.size() >= 12) {
    // the side's curvature gives the axis better than the line does
    const CylinderAxis fit = FitCylinderAxis(side, part.radius, axis, on_axis);
    if (fit.ok && std::fabs(fit.direction.dot(axis)) > std::cos(20 * M_PI / 180)) {
      axis = fit.direction.dot(up_W) < 0 ? -fit.direction : fit.direction;
      on_axis = fit.point;
    }
  }
  // keep it near the centroid: a bad circle fit must not throw the start far away
  if ((on_axis - centroid - axis * axis.dot(on_axis - centroid)).norm() > 2 * part.radius) {
    on_axis = centroid - (2 / M_PI) * part.radius * normal;
  }
  *origin_io = on_axis + axis * (top - axis.dot(on_axis - centroid) - 0.5 * part.length);
}

CoarsePose EstimateCoarsePose(const std::vector<Eigen::Vector3d>& segment_W,
                              const Eigen::Vector3d& up_W, const Eigen::Vector3d& camera_W,
                              const PartDims& part, const CoarsePoseOptions& options,
                              double line_inlier, double plane_inlier, Rng& rng,
                              const Eigen::Vector3d* axis_W) {
  CoarsePose out;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero(), axis;
  if (axis_W) {
    axis = axis_W->normalized();
    out.line.ok = true;
    out.line.direction = axis;
    out.line.inliers = static_cast<int>(segment_W.size());
  } else if (options.init == InitKind::kPca) {
    PrincipalAxis(segment_W, &centroid, &axis);
    out.line.ok = true;
    out.line.point = centroid;
    out.line.direction = axis;
    out.line.inliers = static_cast<int>(segment_W.size());
  } else {
    out.line = FitLineRansac(segment_W, line_inlier, options.ransac_iterations, rng);
    if (!out.line.ok || out.line.inliers < 3) {
      out.reason = "RANSAC found no axis line";
      return out;
    }
    axis = out.line.direction;
  }
  if (axis.dot(up_W) < 0) axis = -axis;
  out.line.direction = axis;
  out.plane = FitPlaneParallelRansac(segment_W, axis, plane_inlier, options.ransac_iterations, rng);
  if (!out.plane.ok || out.plane.inliers < 3) {
    out.reason = "RANSAC found no plane parallel to the axis";
    return out;
  }
  for (const auto& p : segment_W) centroid += p;
  centroid /= static_cast<double>(segment_W.size());
  if (options.init == InitKind::kPca && !axis_W) centroid = out.line.point;
  Eigen::Vector3d normal = out.plane.normal;
  if (normal.dot(camera_W - centroid) < 0) normal = -normal;
  out.plane.normal = normal;

  Eigen::Vector3d origin = centroid;
  if (options.centre_origin) {
    CentreOnPart(segment_W, up_W, normal, part, options.fit_cylinder && !axis_W, &axis, &origin);
  }
  out.X_WP = PaperFrame(axis, normal, origin);
  out.ok = true;
  return out;
}

}  // namespace traytwin::perception

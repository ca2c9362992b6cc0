#include "sim/tilt_geometry.h"

#include <algorithm>
#include <cmath>

#include "common/errors.h"
#include "common/lean.h"

namespace traytwin::sim {
double MaxTilt(const HoleGeometry& hole, const PartDims& part) {
  return MaxLean(hole.radius, hole.depth, part.radius, kRimGap);
}

PartRest UprightRest(const HoleGeometry& hole, const PartDims& part, const Eigen::Vector2d& offset,
                     double spin) {
  PartRest rest;
  rest.X_HP.linear() = Eigen::AngleAxisd(spin, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  rest.X_HP.translation() = Eigen::Vector3d(offset.x(), offset.y(), -hole.depth + part.length / 2);
  return rest;
}

PartRest TiltedRest(const HoleGeometry& hole, const PartDims& part, double tilt, double azimuth,
                    double spin) {
  TT_DEMAND(tilt > 0 && tilt <= MaxTilt(hole, part) + 1e-12);
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d u(std::cos(azimuth), std::sin(azimuth), 0.0);  // lean direction
  const Eigen::Vector3d k = z.cross(u);                                // tilt rotation axis
  const Eigen::Matrix3d R_tilt = Eigen::AngleAxisd(tilt, k).toRotationMatrix();
  const Eigen::Vector3d a = R_tilt * z;  // part axis
  const Eigen::Vector3d e = R_tilt * u;  // across the bottom face, toward the low corner

  // Low corner on the floor, leaning side just clear of the rim.
  const double x_low = hole.radius - kRimGap - hole.depth * std::tan(tilt);
  const Eigen::Vector3d low_corner = x_low * u - hole.depth * z;
  const Eigen::Vector3d bottom_centre = low_corner - part.radius * e;

  PartRest rest;
  rest.X_HP.linear() = R_tilt * Eigen::AngleAxisd(spin, z).toRotationMatrix();
  rest.X_HP.translation() = bottom_centre + 0.5 * part.length * a;

  // The seat's top plane holds the bottom face: it passes through the low corner with the
  // part's axis as normal. The box is the tray-aligned square under the hole, tilted.
  rest.has_seat = true;
  const double half = hole.radius / std::cos(tilt);
  const double half_thick = 0.5 * (2 * half * std::sin(tilt) + 1e-3);
  const Eigen::Vector3d top_centre(0, 0, -hole.depth + x_low * std::tan(tilt));
  rest.seat.X_HS.linear() = R_tilt;
  rest.seat.X_HS.translation() = top_centre - half_thick * a;
  rest.seat.half_size = Eigen::Vector3d(half, half, half_thick);
  return rest;
}

double TiltOf(const Eigen::Isometry3d& X_HP) {
  const double c = std::clamp(X_HP.linear()(2, 2), -1.0, 1.0);
  return std::acos(c);
}

double LowestPointZ(const Eigen::Isometry3d& X_WP, const PartDims& part) {
  const double az = std::fabs(X_WP.linear()(2, 2));
  return X_WP.translation().z() - 0.5 * part.length * az -
         part.radius * std::sqrt(std::max(0.0, 1 - az * az));
}

}  // namespace traytwin::sim

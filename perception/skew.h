#pragma once
/// The cross-product matrix, for small rigid motions: a turn w moves a point p by w x p =
/// Skew(w) p = -Skew(p) w, which is how every pose covariance here is carried to a point.

#include <Eigen/Core>

namespace traytwin::perception {

inline Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return s;
}

}  // namespace traytwin::perception

#pragma once
/// Pinhole camera model with OpenCV axes: x right, y down, z forward (the optical axis).
/// Pixel (u, v) = (0, 0) is the centre of the top-left pixel.

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace traytwin::perception {

/// Physical bounds of a camera file's intrinsics: image sides in pixels, focal lengths in
/// pixels (1 px is a 90 deg field of view on a 2-pixel image; 1e6 px a 0.06 deg one on 1000).
inline constexpr int kMaxImageSide = 16384;
inline constexpr double kMinFocalPx = 1;
inline constexpr double kMaxFocalPx = 1e6;

struct CameraIntrinsics {
  int width = 0;
  int height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;

  /// Pixel of a point in the camera frame; requires p_C.z() > 0.
  Eigen::Vector2d Project(const Eigen::Vector3d& p_C) const {
    return {fx * p_C.x() / p_C.z() + cx, fy * p_C.y() / p_C.z() + cy};
  }
  /// Point in the camera frame seen at pixel (u, v) with planar depth z (metres along the
  /// optical axis, not along the ray).
  Eigen::Vector3d BackProject(double u, double v, double z) const {
    return {(u - cx) * z / fx, (v - cy) * z / fy, z};
  }
  bool Contains(const Eigen::Vector2d& px) const {
    return px.x() >= -0.5 && px.y() >= -0.5 && px.x() < width - 0.5 && px.y() < height - 0.5;
  }
};

/// Intrinsics of an ideal camera of vertical field of view `fovy` (radians), square pixels and
/// the principal point at the image centre.
CameraIntrinsics IntrinsicsFromFovy(int width, int height, double fovy);

/// Everything needed to turn a depth image into points in the world.
struct CameraInfo {
  CameraIntrinsics intrinsics;
  /// Metres per unit of the 16-bit depth image.
  double depth_scale = 0.001;
  /// Camera pose in the world.
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
};

}  // namespace traytwin::perception

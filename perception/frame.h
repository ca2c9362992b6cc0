#pragma once
/// One RGB-D frame, the exchange format between the simulator, perception and users' own tools
/// (and what a real D415 capture is converted to); io/frame_io.h reads and writes it. On disk a
/// frame directory holds:
///  - rgb.png: 8-bit colour;
///  - depth.png: 16-bit depth, metres = value * depth_scale, 0 = no depth;
///  - mask.png (optional): 16-bit instance ids, 0 = no part;
///  - camera.json: width, height, fx, fy, cx, cy (pixels; no distortion), depth_scale (metres
///    per depth unit), X_WC (4x4 row-major pose of the camera in the world, OpenCV axes:
///    x right, y down, z forward).
/// In memory, rgb is CV_8UC3 in RGB order (not OpenCV's BGR), depth and mask CV_16UC1.

#include <opencv2/core.hpp>
#include <string>

#include "perception/camera.h"

namespace traytwin::perception {

struct Frame {
  CameraInfo camera;
  cv::Mat rgb;
  cv::Mat depth;
  cv::Mat mask;  ///< empty when the frame has none (real captures)

  /// Depth in metres at a pixel; NaN where there is none.
  double DepthAt(int u, int v) const;
};

}  // namespace traytwin::perception

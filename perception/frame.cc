#include "perception/frame.h"

#include <cmath>

namespace traytwin::perception {

double Frame::DepthAt(int u, int v) const {
  if (depth.empty() || u < 0 || v < 0 || u >= depth.cols || v >= depth.rows) return NAN;
  const uint16_t raw = depth.at<uint16_t>(v, u);
  return raw == 0 ? NAN : raw * camera.depth_scale;
}

}  // namespace traytwin::perception

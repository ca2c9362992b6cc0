#include "perception/camera.h"

#include <cmath>

namespace traytwin::perception {

CameraIntrinsics IntrinsicsFromFovy(int width, int height, double fovy) {
  CameraIntrinsics k;
  k.width = width;
  k.height = height;
  k.fx = k.fy = 0.5 * height / std::tan(0.5 * fovy);
  k.cx = 0.5 * (width - 1);
  k.cy = 0.5 * (height - 1);
  return k;
}

}  // namespace traytwin::perception

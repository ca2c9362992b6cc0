#include "perception/depth_to_cloud.h"

namespace traytwin::perception {

std::vector<Eigen::Vector3d> BackProject(const Frame& frame, cv::Rect roi, const cv::Mat& mask,
                                         int mask_id) {
  const cv::Rect image(0, 0, frame.depth.cols, frame.depth.rows);
  roi = roi.area() > 0 ? (roi & image) : image;
  const CameraIntrinsics& k = frame.camera.intrinsics;
  const Eigen::Isometry3d& X_WC = frame.camera.X_WC;
  std::vector<Eigen::Vector3d> points;
  points.reserve(roi.area() / 4);
  for (int v = roi.y; v < roi.y + roi.height; ++v) {
    const uint16_t* d = frame.depth.ptr<uint16_t>(v);
    const uint16_t* m = mask.empty() ? nullptr : mask.ptr<uint16_t>(v);
    for (int u = roi.x; u < roi.x + roi.width; ++u) {
      if (d[u] == 0 || (m && m[u] != mask_id)) continue;
      points.push_back(X_WC * k.BackProject(u, v, d[u] * frame.camera.depth_scale));
    }
  }
  return points;
}

}  // namespace traytwin::perception

#include "io/vsd.h"

#include <algorithm>
#include <cmath>

namespace traytwin::io {

namespace {

constexpr double kNearPlane = 1e-3;  // metres in front of the camera a vertex must lie

// The length of pixel (u, v)'s ray per metre of planar depth.
double RayScale(const perception::CameraIntrinsics& K, int u, int v) {
  const double x = (u - K.cx) / K.fx, y = (v - K.cy) / K.fy;
  return std::sqrt(x * x + y * y + 1.0);
}

// The mesh's vertices in the camera, and whether all lie beyond the near plane.
bool VerticesInCamera(const TriangleMesh& mesh, const Eigen::Isometry3d& X_CP,
                      std::vector<Eigen::Vector3d>* p_C) {
  p_C->clear();
  p_C->reserve(mesh.vertices.size());
  for (const Eigen::Vector3d& v : mesh.vertices) {
    p_C->push_back(X_CP * v);
    if (p_C->back().z() < kNearPlane) return false;
  }
  return true;
}

// Fills `dist` (window-sized) with the nearest planar depth of triangle (a, b, c), given in the
// camera, where it covers a pixel centre.
void RasteriseTriangle(const perception::CameraIntrinsics& K, const Eigen::Vector3d& a,
                       const Eigen::Vector3d& b, const Eigen::Vector3d& c, const cv::Rect& window,
                       cv::Mat* depth) {
  const Eigen::Vector2d pa = K.Project(a), pb = K.Project(b), pc = K.Project(c);
  const double area = (pb - pa).x() * (pc - pa).y() - (pb - pa).y() * (pc - pa).x();
  if (std::abs(area) < 1e-12) return;
  const int u_lo =
      std::max(window.x, static_cast<int>(std::ceil(std::min({pa.x(), pb.x(), pc.x()}))));
  const int u_hi = std::min(window.x + window.width - 1,
                            static_cast<int>(std::floor(std::max({pa.x(), pb.x(), pc.x()}))));
  const int v_lo =
      std::max(window.y, static_cast<int>(std::ceil(std::min({pa.y(), pb.y(), pc.y()}))));
  const int v_hi = std::min(window.y + window.height - 1,
                            static_cast<int>(std::floor(std::max({pa.y(), pb.y(), pc.y()}))));
  const auto edge = [](const Eigen::Vector2d& p, const Eigen::Vector2d& q, double u, double v) {
    return (q.x() - p.x()) * (v - p.y()) - (q.y() - p.y()) * (u - p.x());
  };
  for (int v = v_lo; v <= v_hi; ++v) {
    for (int u = u_lo; u <= u_hi; ++u) {
      // barycentric weights of the pixel centre, all of one sign inside the triangle
      const double wa = edge(pb, pc, u, v) / area, wb = edge(pc, pa, u, v) / area,
                   wc = edge(pa, pb, u, v) / area;
      if (wa < 0 || wb < 0 || wc < 0) continue;
      // the inverse depth is linear in the image
      const double z = 1.0 / (wa / a.z() + wb / b.z() + wc / c.z());
      double& d = depth->at<double>(v - window.y, u - window.x);
      if (d == 0 || z < d) d = z;
    }
  }
}

}  // namespace

cv::Mat RenderDistance(const TriangleMesh& mesh, const perception::CameraIntrinsics& K,
                       const Eigen::Isometry3d& X_CP, const cv::Rect& window) {
  cv::Mat dist(window.height, window.width, CV_64FC1, cv::Scalar(0));
  std::vector<Eigen::Vector3d> p_C;
  p_C.reserve(mesh.vertices.size());
  for (const Eigen::Vector3d& v : mesh.vertices) p_C.push_back(X_CP * v);
  for (const auto& f : mesh.faces) {
    const Eigen::Vector3d &a = p_C[f[0]], &b = p_C[f[1]], &c = p_C[f[2]];
    if (a.z() < kNearPlane || b.z() < kNearPlane || c.z() < kNearPlane) continue;
    RasteriseTriangle(K, a, b, c, window, &dist);
  }
  for (int r = 0; r < dist.rows; ++r) {
    for (int col = 0; col < dist.cols; ++col) {
      dist.at<double>(r, col) *= RayScale(K, col + window.x, r + window.y);
    }
  }
  return dist;
}

cv::Rect VsdWindow(const TriangleMesh& mesh, const perception::CameraIntrinsics& K,
                   const Eigen::Isometry3d& X_CP_est, const Eigen::Isometry3d& X_CP_true) {
  double lo_u = INFINITY, lo_v = INFINITY, hi_u = -INFINITY, hi_v = -INFINITY;
  std::vector<Eigen::Vector3d> p_C;
  for (const Eigen::Isometry3d* X : {&X_CP_est, &X_CP_true}) {
    if (!VerticesInCamera(mesh, *X, &p_C)) return {};
    for (const Eigen::Vector3d& p : p_C) {
      const Eigen::Vector2d uv = K.Project(p);
      lo_u = std::min(lo_u, uv.x());
      hi_u = std::max(hi_u, uv.x());
      lo_v = std::min(lo_v, uv.y());
      hi_v = std::max(hi_v, uv.y());
    }
  }
  // clamped before the conversion, so a pose far outside the image cannot overflow an int
  const auto clamp = [](double x, int n) {
    return static_cast<int>(std::clamp(x, -1.0, double(n)));
  };
  const int u0 = std::max(0, clamp(std::floor(lo_u) - 1, K.width));
  const int v0 = std::max(0, clamp(std::floor(lo_v) - 1, K.height));
  const int u1 = std::min(K.width - 1, clamp(std::ceil(hi_u) + 1, K.width));
  const int v1 = std::min(K.height - 1, clamp(std::ceil(hi_v) + 1, K.height));
  if (u1 < u0 || v1 < v0) return {};
  return {u0, v0, u1 - u0 + 1, v1 - v0 + 1};
}

std::vector<double> Vsd(const TriangleMesh& mesh, const perception::CameraIntrinsics& K,
                        const Eigen::Isometry3d& X_CP_est, const Eigen::Isometry3d& X_CP_true,
                        const cv::Mat& depth_test, double depth_scale, double delta,
                        const std::vector<double>& taus, double diameter) {
  std::vector<double> errors(taus.size(), 1.0);
  const cv::Rect window = VsdWindow(mesh, K, X_CP_est, X_CP_true);
  if (window.empty()) return errors;
  const cv::Mat est = RenderDistance(mesh, K, X_CP_est, window);
  const cv::Mat gt = RenderDistance(mesh, K, X_CP_true, window);
  long union_count = 0;
  std::vector<double> dists;  // |G - E| / diameter over the intersection
  for (int r = 0; r < window.height; ++r) {
    for (int c = 0; c < window.width; ++c) {
      const int u = c + window.x, v = r + window.y;
      const double d = depth_test.at<uint16_t>(v, u) * depth_scale * RayScale(K, u, v);
      const double g = gt.at<double>(r, c), e = est.at<double>(r, c);
      const bool visible_gt = g > 0 && (g - d <= delta || d == 0);
      const bool visible_est = (e > 0 && (e - d <= delta || d == 0)) || (visible_gt && e > 0);
      union_count += visible_gt || visible_est;
      if (visible_gt && visible_est) dists.push_back(std::abs(g - e) / diameter);
    }
  }
  if (union_count == 0) return errors;
  const long complement = union_count - static_cast<long>(dists.size());
  for (size_t k = 0; k < taus.size(); ++k) {
    const auto above =
        std::count_if(dists.begin(), dists.end(), [&](double x) { return x >= taus[k]; });
    errors[k] = static_cast<double>(above + complement) / static_cast<double>(union_count);
  }
  return errors;
}

}  // namespace traytwin::io

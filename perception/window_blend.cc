#include "perception/window_blend.h"

#include <algorithm>
#include <cmath>

#include "common/errors.h"

namespace traytwin::perception {

struct WindowBlend::Patch {
  int u0 = 0, v0 = 0, width = 0, height = 0;
  std::vector<double> depth;  // planar depth of the surface each pixel sees, INFINITY where none
  bool Holds(int u, int v) const { return u >= u0 && v >= v0 && u < u0 + width && v < v0 + height; }
};

WindowBlend::WindowBlend(const BlendScene& scene) : scene_(scene) {
  TT_DEMAND(scene_.camera != nullptr);
  TT_DEMAND(scene_.window_px >= 1 && scene_.window_px % 2 == 1);
  X_CW_ = scene_.camera->X_WC.inverse();
  X_TW_ = scene_.X_WT.inverse();
  hole_T_ = X_TW_ * scene_.hole_W;
  if (scene_.cloud && !scene_.cloud->points.empty()) {
    // each sample stands for an even share of the part's surface (its bounding cylinder's)
    const PartDims& p = scene_.part;
    const double area = 2 * M_PI * p.radius * (p.length + p.radius);
    splat_ = std::sqrt(area / (M_PI * scene_.cloud->points.size()));
  }
}

double WindowBlend::PartDepth(const Eigen::Isometry3d& X_PW, const Eigen::Vector3d& o_W,
                              const Eigen::Vector3d& d_W) const {
  // the ray o + t d (t: planar depth) against the closed cylinder, in the part's frame
  const Eigen::Vector3d o = X_PW * o_W, d = X_PW.linear() * d_W;
  const double r = scene_.part.radius, h = 0.5 * scene_.part.length;
  double best = INFINITY;
  const double a = d.x() * d.x() + d.y() * d.y();
  if (a > 1e-18) {
    const double b = 2 * (o.x() * d.x() + o.y() * d.y());
    const double c = o.x() * o.x() + o.y() * o.y() - r * r;
    const double disc = b * b - 4 * a * c;
    if (disc >= 0) {
      const double t = (-b - std::sqrt(disc)) / (2 * a);
      if (t > 0 && std::fabs(o.z() + t * d.z()) <= h) best = t;
    }
  }
  if (std::fabs(d.z()) > 1e-12) {
    for (double end : {-h, h}) {
      const double t = (end - o.z()) / d.z();
      const Eigen::Vector3d p = o + t * d;
      if (t > 0 && t < best && p.head<2>().squaredNorm() <= r * r) best = t;
    }
  }
  return best;
}

double WindowBlend::TrayDepth(const Eigen::Vector3d& o_W, const Eigen::Vector3d& d_W) const {
  // the tray's top (z = the hole's rim in the tray's frame), and inside the hole its floor or
  // its wall, met from inside
  const Eigen::Vector3d o = X_TW_ * o_W, d = X_TW_.linear() * d_W;
  if (!(d.z() < -1e-12)) return INFINITY;
  const double top = hole_T_.z();
  const double t_top = (top - o.z()) / d.z();
  if (t_top <= 0) return INFINITY;
  const Eigen::Vector2d centre = hole_T_.head<2>();
  const double R = scene_.hole_radius;
  if (((o + t_top * d).head<2>() - centre).squaredNorm() > R * R) return t_top;
  const double t_floor = (top - scene_.hole_depth - o.z()) / d.z();
  if (((o + t_floor * d).head<2>() - centre).squaredNorm() <= R * R) return t_floor;
  const Eigen::Vector2d oc = o.head<2>() - centre, dd = d.head<2>();
  const double a = dd.squaredNorm(), b = 2 * oc.dot(dd), c = oc.squaredNorm() - R * R;
  const double disc = std::max(0.0, b * b - 4 * a * c);
  return a > 1e-18 ? std::clamp((-b + std::sqrt(disc)) / (2 * a), t_top, t_floor) : t_floor;
}

bool WindowBlend::Bounds(const Eigen::Isometry3d& X_WP, int* u0, int* v0, int* u1, int* v1) const {
  const CameraIntrinsics& K = scene_.camera->intrinsics;
  const double r = scene_.part.radius, h = 0.5 * scene_.part.length;
  double lo_u = INFINITY, lo_v = INFINITY, hi_u = -INFINITY, hi_v = -INFINITY;
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector3d corner((k & 1 ? r : -r), (k & 2 ? r : -r), (k & 4 ? h : -h));
    const Eigen::Vector3d p_C = X_CW_ * (X_WP * corner);
    if (!(p_C.z() > 1e-6)) return false;
    const Eigen::Vector2d px = K.Project(p_C);
    lo_u = std::min(lo_u, px.x());
    hi_u = std::max(hi_u, px.x());
    lo_v = std::min(lo_v, px.y());
    hi_v = std::max(hi_v, px.y());
  }
  // every window of a pixel the part can cover, and the samples an edge widened beside it
  const int pad = scene_.window_px / 2 + 2;
  *u0 = std::max(0, static_cast<int>(std::floor(lo_u)) - pad);
  *v0 = std::max(0, static_cast<int>(std::floor(lo_v)) - pad);
  *u1 = std::min(K.width, static_cast<int>(std::ceil(hi_u)) + pad + 1);
  *v1 = std::min(K.height, static_cast<int>(std::ceil(hi_v)) + pad + 1);
  return *u1 > *u0 && *v1 > *v0;
}

const WindowBlend::TrayCache& WindowBlend::TrayOver(int u0, int v0, int u1, int v1) const {
  TrayCache& c = tray_;
  if (!c.depth.empty() && u0 >= c.u0 && v0 >= c.v0 && u1 <= c.u1 && v1 <= c.v1) return c;
  // the region asked for, and room for the part to move a little
  constexpr int kRoom = 4;
  c.u0 = u0 - kRoom;
  c.v0 = v0 - kRoom;
  c.u1 = u1 + kRoom;
  c.v1 = v1 + kRoom;
  const CameraIntrinsics& K = scene_.camera->intrinsics;
  const Eigen::Vector3d o_W = scene_.camera->X_WC.translation();
  const Eigen::Matrix3d R_WC = scene_.camera->X_WC.linear();
  c.depth.resize(static_cast<size_t>(c.u1 - c.u0) * (c.v1 - c.v0));
  for (int v = c.v0; v < c.v1; ++v) {
    for (int u = c.u0; u < c.u1; ++u) {
      const Eigen::Vector3d d_W = R_WC * Eigen::Vector3d((u - K.cx) / K.fx, (v - K.cy) / K.fy, 1);
      c.depth[(v - c.v0) * (c.u1 - c.u0) + (u - c.u0)] = TrayDepth(o_W, d_W);
    }
  }
  return c;
}

WindowBlend::Patch WindowBlend::Render(const Eigen::Isometry3d& X_WP, int u0, int v0, int u1,
                                       int v1) const {
  const CameraIntrinsics& K = scene_.camera->intrinsics;
  Patch p;
  p.u0 = u0;
  p.v0 = v0;
  p.width = u1 - u0;
  p.height = v1 - v0;
  p.depth.assign(static_cast<size_t>(p.width) * p.height, INFINITY);
  const Eigen::Vector3d o_W = scene_.camera->X_WC.translation();
  const Eigen::Matrix3d R_WC = scene_.camera->X_WC.linear();
  const Eigen::Isometry3d X_PW = X_WP.inverse();
  const TrayCache& tray = TrayOver(u0, v0, u1, v1);
  const int tray_width = tray.u1 - tray.u0;
  for (int v = v0; v < v1; ++v) {
    for (int u = u0; u < u1; ++u) {
      const Eigen::Vector3d d_W = R_WC * Eigen::Vector3d((u - K.cx) / K.fx, (v - K.cy) / K.fy, 1);
      const double part = scene_.cloud ? INFINITY : PartDepth(X_PW, o_W, d_W);
      p.depth[(v - v0) * p.width + (u - u0)] =
          std::min(part, tray.depth[(v - tray.v0) * tray_width + (u - tray.u0)]);
    }
  }
  if (scene_.cloud) {
    // a mesh part's samples, each over the pixels its share of the surface covers
    for (const Eigen::Vector3d& q : scene_.cloud->points) {
      const Eigen::Vector3d q_C = X_CW_ * (X_WP * q);
      if (!(q_C.z() > 1e-6)) continue;
      const Eigen::Vector2d px = K.Project(q_C);
      const int reach = static_cast<int>(std::floor(splat_ * K.fx / q_C.z()));
      const int uc = static_cast<int>(std::lround(px.x())),
                vc = static_cast<int>(std::lround(px.y()));
      for (int v = vc - reach; v <= vc + reach; ++v) {
        for (int u = uc - reach; u <= uc + reach; ++u) {
          if (!p.Holds(u, v)) continue;
          double& z = p.depth[(v - v0) * p.width + (u - u0)];
          z = std::min(z, q_C.z());
        }
      }
    }
  }
  return p;
}

namespace {

// The depth the matcher reads at (u, v) of a patch (`disparity` over it, 0 where nothing): its
// window's mean disparity where the window spans less than kBlendSpanPx, the centre's own where
// it spans more; 0 where the centre sees nothing.
template <typename P>
double Blended(const P& patch, const std::vector<double>& disparity, int u, int v, int half,
               double fb) {
  auto at = [&](int x, int y) {
    return disparity[static_cast<size_t>(y - patch.v0) * patch.width + (x - patch.u0)];
  };
  const double centre = at(u, v);
  if (!(centre > 0)) return 0;
  double lo = INFINITY, hi = -INFINITY, sum = 0;
  int n = 0;
  for (int y = std::max(v - half, patch.v0); y <= std::min(v + half, patch.v0 + patch.height - 1);
       ++y) {
    for (int x = std::max(u - half, patch.u0); x <= std::min(u + half, patch.u0 + patch.width - 1);
         ++x) {
      const double d = at(x, y);
      if (!(d > 0)) continue;
      lo = std::min(lo, d);
      hi = std::max(hi, d);
      sum += d;
      ++n;
    }
  }
  if (hi - lo >= kBlendSpanPx) return fb / centre;
  return fb * n / sum;
}

std::vector<double> DisparityOf(const std::vector<double>& depth, double fb) {
  std::vector<double> d(depth.size());
  for (size_t i = 0; i < depth.size(); ++i) d[i] = std::isfinite(depth[i]) ? fb / depth[i] : 0.0;
  return d;
}

}  // namespace

void WindowBlend::Offsets(const Eigen::Isometry3d& X_WP,
                          const std::vector<Eigen::Vector3d>& samples_W,
                          std::vector<Eigen::Vector3d>* offsets_W) const {
  offsets_W->assign(samples_W.size(), Eigen::Vector3d::Zero());
  if (scene_.window_px <= 1) return;
  int u0, v0, u1, v1;
  if (!Bounds(X_WP, &u0, &v0, &u1, &v1)) return;
  const Patch patch = Render(X_WP, u0, v0, u1, v1);
  const CameraIntrinsics& K = scene_.camera->intrinsics;
  const double fb = K.fx * scene_.baseline;
  const std::vector<double> disparity = DisparityOf(patch.depth, fb);
  const Eigen::Vector3d o_W = scene_.camera->X_WC.translation();
  for (size_t i = 0; i < samples_W.size(); ++i) {
    const Eigen::Vector3d s_C = X_CW_ * samples_W[i];
    if (!(s_C.z() > 1e-6)) continue;
    const Eigen::Vector2d px = K.Project(s_C);
    const int u = static_cast<int>(std::lround(px.x())), v = static_cast<int>(std::lround(px.y()));
    if (!patch.Holds(u, v)) continue;
    const size_t at = static_cast<size_t>(v - patch.v0) * patch.width + (u - patch.u0);
    const double surface = patch.depth[at];
    const double blended = Blended(patch, disparity, u, v, scene_.window_px / 2, fb);
    if (!std::isfinite(surface) || !(blended > 0)) continue;
    (*offsets_W)[i] = (blended - surface) / s_C.z() * (samples_W[i] - o_W);
  }
}

void WindowBlend::DepthAt(const Eigen::Isometry3d& X_WP, int u, int v, double* surface,
                          double* blended) const {
  const int half = scene_.window_px / 2;
  const Patch patch = Render(X_WP, u - half, v - half, u + half + 1, v + half + 1);
  const double fb = scene_.camera->intrinsics.fx * scene_.baseline;
  const std::vector<double> disparity = DisparityOf(patch.depth, fb);
  const size_t at = static_cast<size_t>(half) * patch.width + half;
  *surface = std::isfinite(patch.depth[at]) ? patch.depth[at] : 0;
  *blended = Blended(patch, disparity, u, v, half, fb);
}

}  // namespace traytwin::perception

// The tray's edges in the images: where along each predicted rim and outline sample the colour
// image (or, where it cannot tell, the depth image) has the top face's edge, and which depth
// points see the face.

#include <algorithm>
#include <cmath>

#include "perception/tray_localisation_internal.h"

namespace traytwin::perception::tray_internal {
namespace {

// Lines are read every half pixel, at their nearest pixels; each side of an edge must hold for
// kLevel steps (1.5 pixels).
constexpr double kStepPx = 0.5;
constexpr int kLevel = 3;
static_assert(kLevel * kStepPx == kEdgeSidePx, "the side an edge must hold");

// Which image shows a rim point's edge, if any (kNone). The far side of a rim, where the line
// of sight from the rim back to the camera passes over the hole, is left out: whatever stands in
// the hole (its part) may hide it, a few millimetres up, too little for the depth to tell. On the
// near side, just inside the rim, the line of sight meets in an empty hole the opposite wall (it
// leaves the hole's circle before it is a hole's depth down) or the floor. Next to a wall the
// colour image has the edge (the wall is darker than the face); next to the floor it may have
// none, the floor being lit as the face, and shows a part's edge beside the floor instead. The
// floor lies a hole's depth below the face, so there the depth image has the edge, where that
// step is at least twice the distance within which a depth pixel counts as the face (so that
// noise hardly ever takes the floor for the face).
Kind RimKind(const TrayShape& shape, const Eigen::Vector3d& camera_T, const Eigen::Vector3d& rim_T,
             const Eigen::Vector3d& radial_T, double face_reach) {
  const Eigen::Vector3d sight = rim_T - camera_T;
  const Eigen::Vector2d across = sight.head<2>() / std::max(1e-9, -sight.z());  // per metre down
  const double outward = radial_T.head<2>().dot(across);
  if (outward > 0) return kNone;
  const double chord = -2 * shape.radius * outward / std::max(1e-12, across.norm());
  if (chord <= shape.depth * across.norm()) return kRimColour;
  return shape.depth >= 2 * face_reach ? kRimDepth : kNone;
}

// Median planar depth over the 3x3 pixels around (u, v); 0 when none has depth.
double DepthAround(const Frame& frame, int u, int v) {
  double z[9];
  int n = 0;
  for (int y = std::max(0, v - 1); y <= std::min(frame.depth.rows - 1, v + 1); ++y) {
    const uint16_t* d = frame.depth.ptr<uint16_t>(y);
    for (int x = std::max(0, u - 1); x <= std::min(frame.depth.cols - 1, u + 1); ++x) {
      if (d[x]) z[n++] = d[x] * frame.camera.depth_scale;
    }
  }
  if (n == 0) return 0;
  std::nth_element(z, z + n / 2, z + n);
  return z[n / 2];
}

struct Profile {
  std::vector<Eigen::Vector2i> pixel;
  std::vector<char> top;
};

// The edge nearest `u` along `n` (unit, toward the top face) where the image goes from not-top
// to top, within [-back, ahead] pixels. The line is read at its nearest pixels (each side must
// hold for 1.5 pixels); the edge lies between the centres of the last pixel off the face and the
// first on it, where a rendered (or sampled) image puts a step anywhere with equal chance, so at
// their midpoint. False when there is none.
bool FindEdge(const GreyImage& image, const Eigen::Vector2d& u, const Eigen::Vector2d& n,
              double back, double ahead, Profile* profile, double* offset) {
  const int first = -static_cast<int>(std::floor(back / kStepPx)) - kLevel;
  const int last = static_cast<int>(std::floor(ahead / kStepPx)) + kLevel;
  const int count = last - first + 1;
  profile->pixel.resize(count);
  profile->top.resize(count);
  for (int i = 0; i < count; ++i) {
    const Eigen::Vector2d p = u + (first + i) * kStepPx * n;
    const Eigen::Vector2i px(static_cast<int>(std::lround(p.x())),
                             static_cast<int>(std::lround(p.y())));
    const float g = image.Pixel(px.x(), px.y());
    if (g < 0) return false;
    profile->pixel[i] = px;
    profile->top[i] = std::abs(g - image.top_level) <= image.top_tolerance;
  }
  const std::vector<char>& top = profile->top;
  int best = -1;
  double best_distance = 1e9;
  for (int i = kLevel; i + kLevel < count; ++i) {
    bool edge = true;
    for (int k = 0; k <= kLevel && edge; ++k) edge = !top[i - k] && (k == kLevel || top[i + 1 + k]);
    const double distance = std::abs((first + i + 0.5) * kStepPx);
    if (edge && distance < best_distance) {
      best = i;
      best_distance = distance;
    }
  }
  if (best < 0) return false;
  const Eigen::Vector2d mid =
      0.5 * (profile->pixel[best] + profile->pixel[best + 1]).cast<double>();
  *offset = (mid - u).dot(n);
  return true;
}

// The depth image's edge nearest `u` along `n` (unit, toward the face) where its pixels go from
// off the face (deeper, or nearer: then the edge is hidden and false is returned) to on it,
// within [-back, ahead] pixels; halfway between the last pixel off and the first on. Pixels
// without depth are skipped, up to two pixels of them.
bool FindDepthEdge(const Frame& frame, const DepthNoise& noise, double inlier_sigmas,
                   const Eigen::Vector3d& normal, double offset, const Eigen::Vector2d& u,
                   const Eigen::Vector2d& n, double back, double ahead, double* edge) {
  enum State { kFaceDepth, kDeeper, kNearer };
  const CameraIntrinsics& k = frame.camera.intrinsics;
  const int first = -static_cast<int>(std::floor(back / kStepPx)) - kLevel;
  const int last = static_cast<int>(std::floor(ahead / kStepPx)) + kLevel;
  thread_local std::vector<std::pair<double, State>> seen;  // position along n, state
  seen.clear();
  for (int i = first; i <= last; ++i) {
    const Eigen::Vector2d q = u + i * kStepPx * n;
    const int x = static_cast<int>(std::lround(q.x())), y = static_cast<int>(std::lround(q.y()));
    if (x < 0 || y < 0 || x >= frame.depth.cols || y >= frame.depth.rows) return false;
    const uint16_t d = frame.depth.at<uint16_t>(y, x);
    if (d == 0) continue;
    const double z_face = offset / normal.dot(k.BackProject(x, y, 1.0));
    const double dz = d * frame.camera.depth_scale - z_face;
    const double reach = inlier_sigmas * noise.AxialSigma(z_face, k.fx);
    seen.push_back({i * kStepPx, std::abs(dz) <= reach ? kFaceDepth : dz > 0 ? kDeeper : kNearer});
  }
  const double side = kLevel * kStepPx;
  double best = 1e9;
  bool found = false, hidden = false;
  for (size_t j = 0; j + 1 < seen.size(); ++j) {
    const auto& [a, off] = seen[j];
    const auto& [b, on] = seen[j + 1];
    if (off == kFaceDepth || on != kFaceDepth || b - a > 2.0) continue;
    const double at = 0.5 * (a + b);
    if (at < -back || at > ahead || std::abs(at) >= std::abs(best)) continue;
    // each side holds for 1.5 pixels
    bool holds = true;
    for (const auto& [c, state] : seen) {
      if (c >= a - side && c < a) holds &= state != kFaceDepth;
      if (c > b && c <= b + side) holds &= state == kFaceDepth;
    }
    if (!holds) continue;
    best = at;
    found = true;
    hidden = off == kNearer;
  }
  if (!found || hidden) return false;
  *edge = best;
  return true;
}

class EdgeSearch {
 public:
  explicit EdgeSearch(const FitInputs& in) : in_(in) {}

  Observations Observe(const Eigen::Isometry3d& X_CT, const std::vector<EdgeModel>& models,
                       double window_px, double band, int stride) {
    Observations obs;
    const CameraIntrinsics& k = in_.frame.camera.intrinsics;
    const Eigen::Matrix3d R = X_CT.linear();
    const Eigen::Vector3d normal = R.col(2);
    const double offset = normal.dot(X_CT.translation());
    for (const EdgeModel& m : models) {
      const Eigen::Vector3d p = X_CT * m.p_T;
      if (p.z() <= 0) continue;
      Eigen::Matrix<double, 2, 3> J;
      J << k.fx / p.z(), 0, -k.fx * p.x() / (p.z() * p.z()), 0, k.fy / p.z(),
          -k.fy * p.y() / (p.z() * p.z());
      const Eigen::Vector2d u = k.Project(p);
      const Eigen::Vector2d along = J * (R * Eigen::Vector3d::UnitZ().cross(m.toward_top_T));
      const Eigen::Vector2d toward = J * (R * m.toward_top_T);
      if (along.norm() < 1e-9) continue;
      Eigen::Vector2d n(-along.y(), along.x());
      n.normalize();
      if (n.dot(toward) < 0) n = -n;
      const double px_per_m = n.dot(toward);
      if (px_per_m <= 0 || !k.Contains(u)) continue;
      ++obs.searched;
      const double back = std::min(window_px, m.back * px_per_m);
      const double ahead = std::min(window_px, m.ahead * px_per_m);
      double s;
      if (m.kind == kRimDepth) {
        if (!FindDepthEdge(in_.frame, in_.noise, in_.options.inlier_sigmas, normal, offset, u, n,
                           back, ahead, &s))
          continue;
      } else {
        if (!FindEdge(in_.image, u, n, back, ahead, &profile_, &s)) continue;
        // beyond the edge nothing nearer than the face, before it the face itself
        if (Nearer(u + (s - kLevel * kStepPx) * n, normal, offset)) continue;
        if (!OnFace(u + s * n, n, normal, offset)) continue;
      }
      obs.edges.push_back({m.p_T, n, u + s * n, m.kind, m.weight});
    }
    const Eigen::Isometry3d X_TC = X_CT.inverse();
    const Eigen::Vector3d eye = X_TC.translation();
    const double lateral = in_.options.inlier_sigmas * in_.noise.LateralSigma(1.0, k.fx);
    for (size_t i = 0; i < in_.points.size(); i += stride) {
      const DepthPoint& d = in_.points[i];
      const double reach = lateral * d.p_C.z();
      if (band < 0) {
        // rough: the point itself near the face, on the face
        const Eigen::Vector3d p = X_TC * d.p_C.cast<double>();
        if (std::abs(p.z()) <= in_.options.inlier_sigmas * NormalSigma(d, normal) &&
            in_.shape.OnTopFace(p.x(), p.y(), reach)) {
          obs.face.push_back(&d);
        }
        continue;
      }
      // a pixel sees the face where its line of sight meets the face's plane on the face, clear
      // of the holes by its lateral reach, and clear of what stands in a hole up to the fit's
      // reach above the face: the sight line must not pass over a hole that low
      const Eigen::Vector3d ray = X_TC.linear() * k.BackProject(d.u, d.v, 1.0);
      if (ray.z() >= 0) continue;
      const Eigen::Vector3d q = eye - (eye.z() / ray.z()) * ray;
      const double height = in_.options.tukey_constant * NormalSigma(d, normal);
      const Eigen::Vector2d back = -(height / -ray.z()) * ray.head<2>();
      if (in_.shape.SeesFace(q.head<2>(), back, band + reach)) obs.face.push_back(&d);
    }
    return obs;
  }

 private:
  // Planar depth (median of the 3x3 pixels) at `px` less the face's there, and the sensor's
  // sigma at the face; false when there is no depth or no face.
  bool DepthOffFace(const Eigen::Vector2d& px, const Eigen::Vector3d& normal, double offset,
                    double* difference, double* sigma) const {
    const int u = static_cast<int>(std::lround(px.x())), v = static_cast<int>(std::lround(px.y()));
    const double z = DepthAround(in_.frame, u, v);
    const CameraIntrinsics& k = in_.frame.camera.intrinsics;
    const double z_face = offset / normal.dot(k.BackProject(px.x(), px.y(), 1.0));
    if (z <= 0 || z_face <= 0) return false;
    *difference = z - z_face;
    *sigma = in_.noise.AxialSigma(z_face, k.fx);
    return true;
  }
  bool Nearer(const Eigen::Vector2d& px, const Eigen::Vector3d& normal, double offset) const {
    double d, sigma;
    return DepthOffFace(px, normal, offset, &d, &sigma) && d < -in_.options.inlier_sigmas * sigma;
  }
  // Whether the pixels just before the edge lie on the face: the nearest pixels 0.75 and 1.5
  // pixels in, each with depth on the face where it has depth, and one at least with depth.
  bool OnFace(const Eigen::Vector2d& px, const Eigen::Vector2d& n, const Eigen::Vector3d& normal,
              double offset) const {
    const CameraIntrinsics& k = in_.frame.camera.intrinsics;
    int seen = 0;
    for (double at : {0.75, 1.5}) {
      const Eigen::Vector2d q = px + at * n;
      const int u = static_cast<int>(std::lround(q.x())), v = static_cast<int>(std::lround(q.y()));
      if (u < 0 || v < 0 || u >= in_.frame.depth.cols || v >= in_.frame.depth.rows) return false;
      const uint16_t d = in_.frame.depth.at<uint16_t>(v, u);
      if (d == 0) continue;
      const double z_face = offset / normal.dot(k.BackProject(u, v, 1.0));
      if (std::abs(d * in_.frame.camera.depth_scale - z_face) >
          in_.options.inlier_sigmas * in_.noise.AxialSigma(z_face, k.fx))
        return false;
      ++seen;
    }
    return seen > 0;
  }

  const FitInputs& in_;
  Profile profile_;
};

}  // namespace

std::vector<EdgeModel> EdgeModels(const TrayShape& shape, const Eigen::Isometry3d& X_CT,
                                  const CameraIntrinsics& k, const DepthNoise& noise,
                                  const TrayLocalisationOptions& options) {
  const double fx = k.fx;
  const Eigen::Vector3d camera_T = X_CT.inverse().translation();
  // the rims' and outline's length in the image, for the samples' spacing
  const double z_centre = std::max(1e-3, X_CT.translation().z());
  const double length_px =
      (shape.rows * shape.cols * 2 * M_PI * shape.radius + 4 * (shape.half.x() + shape.half.y())) *
      fx / z_centre;
  const double spacing_px = std::max(options.edge_spacing_px, length_px / options.max_edge_samples);
  std::vector<EdgeModel> models;
  const double web = shape.pitch - 2 * shape.radius;
  for (int r = 0; r < shape.rows; ++r) {
    for (int c = 0; c < shape.cols; ++c) {
      const Eigen::Vector2d centre = shape.HoleCentre(r, c);
      const double z = (X_CT * Eigen::Vector3d(centre.x(), centre.y(), 0)).z();
      if (z <= 0) continue;
      const double circumference_px = 2 * M_PI * shape.radius * fx / z;
      const int n = std::max(8, static_cast<int>(std::ceil(circumference_px / spacing_px)));
      for (int i = 0; i < n; ++i) {
        const double a = 2 * M_PI * (i + 0.5) / n;
        const Eigen::Vector3d radial(std::cos(a), std::sin(a), 0);
        const Eigen::Vector3d p =
            Eigen::Vector3d(centre.x(), centre.y(), 0) + shape.radius * radial;
        const Kind kind =
            RimKind(shape, camera_T, p, radial, options.inlier_sigmas * noise.AxialSigma(z, fx));
        if (kind != kNone) models.push_back({p, radial, kind, 0.8 * shape.radius, web, 1.0});
      }
    }
  }
  // the outline's four sides, short of the corners by a sample. A straight edge's samples share
  // the error of its pixel staircase where they share a row (or column) of pixels: a side that
  // crosses m rows counts as m + 1 independent samples however many are taken.
  const double inward = shape.margin + 0.5 * web;
  for (int axis = 0; axis < 2 && shape.outline_known; ++axis) {
    for (double sign : {-1.0, 1.0}) {
      Eigen::Vector3d normal = Eigen::Vector3d::Zero();
      normal[axis] = -sign;
      const int other = 1 - axis;
      const double length = 2 * shape.half[other];
      Eigen::Vector3d mid = Eigen::Vector3d::Zero();
      mid[axis] = sign * shape.half[axis];
      Eigen::Vector3d end = mid;
      end[other] = shape.half[other];
      const Eigen::Vector3d a = X_CT * (2 * mid - end), b = X_CT * end;
      if (a.z() <= 0 || b.z() <= 0) continue;
      const Eigen::Vector2d side = k.Project(b) - k.Project(a);
      const int n = static_cast<int>(std::floor(side.norm() / spacing_px));
      const double weight = std::min(1.0, (1 + side.cwiseAbs().minCoeff()) / std::max(1, n - 1));
      for (int i = 1; i < n; ++i) {
        Eigen::Vector3d p = mid;
        p[other] = -shape.half[other] + length * i / n;
        models.push_back({p, normal, kOutline, 1e9, inward, weight});
      }
    }
  }
  return models;
}

Observations Observe(const FitInputs& in, const Eigen::Isometry3d& X_CT,
                     const std::vector<EdgeModel>& models, double window_px, double band,
                     int stride) {
  return EdgeSearch(in).Observe(X_CT, models, window_px, band, stride);
}

}  // namespace traytwin::perception::tray_internal

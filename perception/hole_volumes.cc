#include "perception/hole_volumes.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>

#include "perception/shape_fit.h"

namespace traytwin::perception {
namespace {

constexpr int kMaxCandidates = 4;

struct Sample {
  Eigen::Vector3d p_T;
  int best = -1;  // the hole nearest whose axis it was measured, relative to the volume's width
  std::array<int, kMaxCandidates> holes{};
  int count = 0;  // candidate holes
};

// Holes by square buckets of one pitch, to find those near a point.
class HoleGrid {
 public:
  HoleGrid(const std::vector<Eigen::Vector2d>& centres, double cell) : cell_(cell) {
    for (size_t h = 0; h < centres.size(); ++h)
      buckets_[Key(centres[h])].push_back(static_cast<int>(h));
  }
  template <typename F>
  void ForNear(const Eigen::Vector2d& p, double reach, F&& f) const {
    const int span = static_cast<int>(std::ceil(reach / cell_));
    const auto [bx, by] = Key(p);
    for (int dy = -span; dy <= span; ++dy) {
      for (int dx = -span; dx <= span; ++dx) {
        const auto it = buckets_.find({bx + dx, by + dy});
        if (it == buckets_.end()) continue;
        for (int h : it->second) f(h);
      }
    }
  }

 private:
  std::pair<int, int> Key(const Eigen::Vector2d& p) const {
    return {static_cast<int>(std::floor(p.x() / cell_)),
            static_cast<int>(std::floor(p.y() / cell_))};
  }
  double cell_;
  std::map<std::pair<int, int>, std::vector<int>> buckets_;
};

// Whether pixel (u, v) is in hole h's crop: any pixel of the hole's volume with the virtual
// boxes (each box holds its hole's whole volume), else only its detections' boxes or masks.
bool InCrop(int u, int v, const std::vector<int>& mine, const std::vector<Detection>& detections,
            bool by_mask, const SegmentationOptions& options) {
  if (options.use_virtual_boxes && !by_mask) return true;
  for (int i : mine) {
    const Detection& d = detections[i];
    if (!d.box.contains({u, v})) continue;
    if (!by_mask || d.mask.at<uint8_t>(v - d.box.y, u - d.box.x)) return true;
  }
  return false;
}

// How far p lies outside the infinite cylinder of radius r about the fitted axis (0 inside).
double OutsideCylinder(const Eigen::Vector3d& p_W, const CylinderAxis& axis, double r) {
  return std::max(0.0, (p_W - axis.point).cross(axis.direction).norm() - r);
}

}  // namespace

double VolumeDepth(const Eigen::Vector3d& p_T, const Eigen::Vector3d& ray_T,
                   const Eigen::Vector2d& centre_T, double radius, double lean_tan, double along,
                   double across) {
  const Eigen::Vector2d rel = p_T.head<2>() - centre_T;
  const Eigen::Vector2d dh = ray_T.head<2>();
  auto depth_at = [&](double t) {
    const double z = p_T.z() + t * ray_T.z();
    return radius + std::max(0.0, z) * lean_tan + across - (rel + t * dh).norm();
  };
  // the sight line's closest approach to the hole's axis, and the two ends of the noise span
  const double dh2 = dh.squaredNorm();
  const double closest = dh2 > 1e-18 ? std::clamp(-rel.dot(dh) / dh2, -along, along) : 0.0;
  return std::max({depth_at(closest), depth_at(-along), depth_at(along)});
}

namespace {

// A first cylinder fit per hole from the samples nearest its axis, for the holes that share
// samples with another (not fitted: the others).
std::vector<CylinderAxis> FirstFits(const std::vector<Sample>& samples, const TrayPrior& tray,
                                    const PartDims& part,
                                    const std::vector<HoleThresholds>& thresholds) {
  const size_t n = tray.holes.size();
  const Eigen::Vector3d up = tray.X_WT.linear().col(2);
  std::vector<char> shares(n, 0);
  for (const Sample& s : samples) {
    if (s.count < 2) continue;
    for (int c = 0; c < s.count; ++c) shares[s.holes[c]] = 1;
  }
  std::vector<std::vector<Eigen::Vector3d>> first(n);
  for (const Sample& s : samples) {
    if (shares[s.best]) first[s.best].push_back(tray.X_WT * s.p_T);
  }
  std::vector<CylinderAxis> fits(n);
  for (size_t h = 0; h < n; ++h) {
    if (static_cast<int>(first[h].size()) < thresholds[h].min_points) continue;
    fits[h] = FitCylinderAxis(first[h], part.radius, up, tray.holes[h].p_W - tray.hole_depth * up);
  }
  return fits;
}

// Of a shared sample's candidate holes, the one whose part's first fit explains it best, within
// the noise: moved along its line of sight by t, off the fitted surface by d across it, in
// standard deviations; the sample's deepest volume where no fit does.
int BestExplained(const Sample& s, const Eigen::Vector3d& p_W, const Eigen::Vector3d& camera_W,
                  const std::vector<CylinderAxis>& fits,
                  const std::vector<HoleThresholds>& thresholds, const PartDims& part) {
  int hole = s.best;
  const Eigen::Vector3d ray_W = (p_W - camera_W).normalized();
  double nearest = kNoiseSigmas;
  for (int c = 0; c < s.count; ++c) {
    const int h = s.holes[c];
    if (!fits[h].ok) continue;
    const HoleThresholds& t = thresholds[h];
    for (double k = -kNoiseSigmas; k <= kNoiseSigmas; k += 1) {
      const double along = k * t.sigma_ray;
      const double off =
          std::hypot(OutsideCylinder(p_W + along * ray_W, fits[h], part.radius) / t.sigma_lateral,
                     along / t.sigma_ray);
      if (off < nearest) {
        nearest = off;
        hole = h;
      }
    }
  }
  return hole;
}

}  // namespace

std::vector<HoleSegment> SegmentByVolumes(const Frame& frame, const TrayPrior& tray,
                                          const PartDims& part, double max_lean,
                                          const TrayPointImage& points,
                                          const std::vector<Detection>& detections,
                                          const std::vector<int>& detection_hole,
                                          const SegmentationOptions& options,
                                          const std::vector<HoleThresholds>& thresholds) {
  const Eigen::Isometry3d X_TW = tray.X_WT.inverse();
  const Eigen::Vector3d camera_T = X_TW * frame.camera.X_WC.translation();
  const double radius = 0.5 * tray.hole_diameter;
  const double lean_tan = std::tan(max_lean);
  const double top = TopLimit(tray, part, max_lean);
  const size_t n = tray.holes.size();

  std::vector<Eigen::Vector2d> centres(n);
  std::vector<std::vector<int>> mine(n);
  std::vector<char> by_mask(n);
  double widest = 0;  // the largest reach of a volume from its axis, noise included
  for (size_t h = 0; h < n; ++h) {
    centres[h] = (X_TW * tray.holes[h].p_W).head<2>();
    mine[h] = DetectionsOf(static_cast<int>(h), detection_hole);
    by_mask[h] = CropsByMask(mine[h], detections, options);
    const HoleThresholds& t = thresholds[h];
    widest = std::max(widest, radius + (top + kNoiseSigmas * t.sigma_height) * lean_tan +
                                  kNoiseSigmas * (t.sigma_ray + t.sigma_lateral));
  }
  const HoleGrid grid(centres, std::max(tray.pitch, 1e-3));

  // each sample's candidate holes: those whose volume it can lie in
  std::vector<Sample> samples;
  const cv::Rect roi = points.roi();
  for (int v = roi.y; v < roi.y + roi.height; ++v) {
    for (int u = roi.x; u < roi.x + roi.width; ++u) {
      if (!points.Valid(u, v)) continue;
      Sample s;
      s.p_T = points.At(u, v);
      if (s.p_T.z() <= 0) continue;
      const Eigen::Vector3d ray = (s.p_T - camera_T).normalized();
      double best = -INFINITY;
      grid.ForNear(s.p_T.head<2>(), widest, [&](int h) {
        const HoleThresholds& t = thresholds[h];
        if (s.p_T.z() < t.surface_clearance || s.p_T.z() > top + kNoiseSigmas * t.sigma_height)
          return;
        const double depth =
            VolumeDepth(s.p_T, ray, centres[h], radius, lean_tan, kNoiseSigmas * t.sigma_ray,
                        kNoiseSigmas * t.sigma_lateral);
        if (depth < 0 || !InCrop(u, v, mine[h], detections, by_mask[h], options)) return;
        if (s.count < kMaxCandidates) s.holes[s.count++] = h;
        // where it was measured, how deep in the volume relative to its width at that height
        const double width = radius + std::max(0.0, s.p_T.z()) * lean_tan;
        const double relative = (width - (s.p_T.head<2>() - centres[h]).norm()) / width;
        if (relative > best) {
          best = relative;
          s.best = h;
        }
      });
      if (s.count > 0) samples.push_back(s);
    }
  }

  const std::vector<CylinderAxis> fits = FirstFits(samples, tray, part, thresholds);

  std::vector<HoleSegment> segs(n);
  for (size_t h = 0; h < n; ++h) {
    segs[h].hole = tray.holes[h].hole;
    segs[h].detections = mine[h];
  }
  for (const Sample& s : samples) {
    const Eigen::Vector3d p_W = tray.X_WT * s.p_T;
    const int hole =
        s.count > 1 ? BestExplained(s, p_W, frame.camera.X_WC.translation(), fits, thresholds, part)
                    : s.best;
    HoleSegment& seg = segs[hole];
    seg.points_W.push_back(p_W);
    const double offset = (s.p_T.head<2>() - centres[hole]).norm();
    seg.seed_offset = seg.seed_offset < 0 ? offset : std::min(seg.seed_offset, offset);
  }
  return segs;
}

}  // namespace traytwin::perception

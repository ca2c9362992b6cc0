#include "sim/stereo_depth.h"

#include <malloc.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <mutex>
#include <opencv2/core/utility.hpp>
#include <vector>

#include "common/errors.h"
#include "common/rng.h"
#include "common/timing.h"
#include "common/units.h"
#include "sim/depth_sensor.h"
#include "sim/layout.h"
#include "sim/mjcf_builder.h"
#include "sim/mujoco_runtime.h"

namespace traytwin::sim {
namespace {

// the pattern is the device's: the same seed for every scene
constexpr uint64_t kPatternSeed = 0x4415d0751ULL;

// Depth steps above this many pixel footprints between neighbours are edges, not surface.
constexpr double kContinuousFootprints = 4.0;

// The view-frame point of pixel (r, c) at planar depth z.
cv::Vec3d Point(double c, double r, double z, double fx, double cx, double cy) {
  return {(c - cx) / fx * z, (r - cy) / fx * z, z};
}

// Each geom's IR albedo, the luminance of its colour, by instance id (the geom's index + 1; 0
// where no geom is seen); `geom_id` gets each geom's instance id, for the renderer.
std::vector<float> IrAlbedos(const mjModel* m, std::vector<uint16_t>* geom_id) {
  geom_id->resize(m->ngeom);
  std::vector<float> albedo_of(m->ngeom + 1, 0.0f);
  for (int g = 0; g < m->ngeom; ++g) {
    (*geom_id)[g] = static_cast<uint16_t>(g + 1);
    const float* rgba =
        m->geom_matid[g] >= 0 ? m->mat_rgba + 4 * m->geom_matid[g] : m->geom_rgba + 4 * g;
    albedo_of[g + 1] = 0.2126f * rgba[0] + 0.7152f * rgba[1] + 0.0722f * rgba[2];
  }
  return albedo_of;
}

}  // namespace

DotPattern::DotPattern(cv::Size size, double spacing_px, double sigma_px) {
  TT_DEMAND(spacing_px > 0 && sigma_px > 0);
  const double variance = sigma_px * sigma_px + 1.0 / 12;  // the spot over a pixel's area
  k_ = -0.5 / variance;
  reach_ = 3.5 * std::sqrt(variance);
  rows_.resize(size.height);
  const long dots = std::lround(double(size.area()) / (spacing_px * spacing_px));
  Rng rng(kPatternSeed);
  for (long i = 0; i < dots; ++i) {
    const double x = rng.Uniform(-0.5, size.width - 0.5);
    const double y = rng.Uniform(-0.5, size.height - 0.5);
    const int r0 = std::max(0, static_cast<int>(std::ceil(y - reach_)));
    const int r1 = std::min(size.height - 1, static_cast<int>(std::floor(y + reach_)));
    for (int r = r0; r <= r1; ++r) {
      rows_[r].emplace_back(static_cast<float>(x),
                            static_cast<float>(std::exp(k_ * (r - y) * (r - y))));
    }
  }
  for (auto& row : rows_) std::sort(row.begin(), row.end());
  // each spot integrates to 2 pi variance
  mean_ = 2 * kPi * variance / (spacing_px * spacing_px);
}

double DotPattern::At(double u, int row) const {
  const auto& dots = rows_[row];
  auto it = std::lower_bound(dots.begin(), dots.end(),
                             std::make_pair(static_cast<float>(u - reach_), 0.0f));
  double sum = 0;
  for (; it != dots.end() && it->first <= u + reach_; ++it) {
    const double dx = it->first - u;
    sum += it->second * std::exp(k_ * dx * dx);
  }
  return sum;
}

cv::Mat IrSignal(const IrView& view, const cv::Mat& projector_depth, const DotPattern& pattern,
                 const StereoConfig& stereo, double fx, double cx, uint64_t speckle_key) {
  TT_DEMAND(view.depth.type() == CV_32FC1 && view.albedo.type() == CV_32FC1);
  TT_DEMAND(projector_depth.size() == view.depth.size());
  const int W = view.depth.cols, H = view.depth.rows;
  const double cy = 0.5 * (H - 1);
  const double mean_pattern = pattern.mean();
  // the projector in this view's frame
  const cv::Vec3d projector(stereo.projector_offset - view.x, 0, 0);
  const auto& normal = NormalTable();
  const float contrast = static_cast<float>(stereo.speckle_contrast);
  cv::Mat signal(H, W, CV_32FC1, cv::Scalar(0));
  cv::parallel_for_(cv::Range(0, H), [&](const cv::Range& rows) {
    for (int r = rows.start; r < rows.end; ++r) {
      const float* z = view.depth.ptr<float>(r);
      const float* albedo = view.albedo.ptr<float>(r);
      const float* pz = projector_depth.ptr<float>(r);
      float* out = signal.ptr<float>(r);
      for (int c = 0; c < W; ++c) {
        if (!(z[c] > 0)) continue;
        const double Z = z[c];
        const double step = kContinuousFootprints * Z / fx;
        const cv::Vec3d X = Point(c, r, Z, fx, cx, cy);
        // the normal from the depth's slopes on the same surface (one-sided at an edge): with
        // X = Z (x', y', 1), x' = (u - cx) / fx, the surface's normal is
        // (fx Zu, fx Zv, -(Z + x' fx Zu + y' fx Zv)) for the slopes Zu, Zv per pixel
        auto Slope = [&](float before, float after) {
          const bool b = before > 0 && std::fabs(before - Z) <= step;
          const bool a = after > 0 && std::fabs(after - Z) <= step;
          return a && b ? 0.5 * (after - before) : a ? after - Z : b ? Z - before : 0.0;
        };
        const double zu = Slope(c > 0 ? z[c - 1] : 0.0f, c + 1 < W ? z[c + 1] : 0.0f);
        const double zv = Slope(r > 0 ? view.depth.ptr<float>(r - 1)[c] : 0.0f,
                                r + 1 < H ? view.depth.ptr<float>(r + 1)[c] : 0.0f);
        const double xp = X[0] / Z, yp = X[1] / Z;
        cv::Vec3d n(fx * zu, fx * zv, -(Z + xp * fx * zu + yp * fx * zv));
        n /= cv::norm(n);  // towards the view: its z is negative while Z > 0

        // where the projector sees this point, on the same row of its image
        const double up_col = fx * (X[0] - projector[0]) / Z + cx;
        double irradiance = 0;
        if (up_col >= 0 && up_col <= W - 1) {
          const int c0 = std::min(W - 2, static_cast<int>(up_col));
          const double t = up_col - c0;
          const double z0 = pz[c0], z1 = pz[c0 + 1];
          // the projector's depth there: interpolated on a surface, the nearer at an edge
          double zp = 0;
          if (z0 > 0 && z1 > 0)
            zp = std::fabs(z1 - z0) < step ? z0 + t * (z1 - z0) : std::min(z0, z1);
          else
            zp = std::max(z0, z1);
          // lit unless something nearer to the projector is on the same ray
          const bool lit = zp > 0 && Z <= zp + 1e-3 + 2e-3 * Z;
          if (lit) {
            const cv::Vec3d L = projector - X;
            const double d2 = L.dot(L);
            const double cosine = std::max(0.0, n.dot(L) / std::sqrt(d2));
            irradiance =
                pattern.At(up_col, r) / mean_pattern * cosine / d2;  // d in metres: 1 at 1 m
            // the laser's speckle: a grain about a pixel wide, different in each imager
            const uint64_t bits = SplitMix64(speckle_key + 0x9e3779b97f4a7c15ULL *
                                                               (static_cast<uint64_t>(r) * W + c));
            irradiance *= std::max(0.0f, 1 + contrast * normal[bits & kNormalMask]);
          }
        }
        out[c] = static_cast<float>(albedo[c] * (irradiance + stereo.ambient_ratio));
      }
    }
  });
  return signal;
}

double AutoExposure(const cv::Mat& signal, const StereoConfig& stereo) {
  std::vector<float> lit;
  lit.reserve(signal.total());
  for (int r = 0; r < signal.rows; ++r) {
    const float* s = signal.ptr<float>(r);
    for (int c = 0; c < signal.cols; ++c) {
      if (s[c] > 0) lit.push_back(s[c]);
    }
  }
  if (lit.empty()) return 1.0;
  auto at = lit.begin() + static_cast<long>(0.99 * (lit.size() - 1));
  std::nth_element(lit.begin(), at, lit.end());
  return *at > 0 ? stereo.exposure_level / *at : 1.0;
}

cv::Mat ExposeIr(const cv::Mat& signal, double gain, const StereoConfig& stereo, uint64_t key) {
  TT_DEMAND(signal.type() == CV_32FC1);
  const int W = signal.cols;
  const double full_well = stereo.full_well_e, read2 = stereo.read_noise_e * stereo.read_noise_e;
  const double per_dn = kIrFullScale / full_well;
  const auto& normal = NormalTable();
  cv::Mat out(signal.size(), CV_16UC1);
  cv::parallel_for_(cv::Range(0, signal.rows), [&](const cv::Range& rows) {
    for (int r = rows.start; r < rows.end; ++r) {
      const float* s = signal.ptr<float>(r);
      uint16_t* o = out.ptr<uint16_t>(r);
      for (int c = 0; c < W; ++c) {
        const double e = std::max(0.0, gain * s[c] * full_well);
        const uint64_t bits =
            SplitMix64(key + 0x9e3779b97f4a7c15ULL * (static_cast<uint64_t>(r) * W + c));
        const double noisy = e + std::sqrt(e + read2) * normal[bits & kNormalMask];
        o[c] =
            static_cast<uint16_t>(std::clamp(std::lround(noisy * per_dn), 0L, long(kIrFullScale)));
      }
    }
  });
  return out;
}

cv::Mat DisparityToColourDepth(const cv::Mat& disparity, double fx, const StereoConfig& stereo,
                               double depth_unit) {
  TT_DEMAND(disparity.type() == CV_32FC1);
  const int W = disparity.cols;
  const double lo = stereo.disparity_shift_px, hi = stereo.disparity_shift_px + stereo.search_px;
  const double shift_per_disparity = stereo.color_offset / stereo.baseline;
  cv::Mat out(disparity.size(), CV_16UC1, cv::Scalar(0));
  for (int r = 0; r < disparity.rows; ++r) {
    const float* d = disparity.ptr<float>(r);
    uint16_t* o = out.ptr<uint16_t>(r);
    for (int c = 0; c < W; ++c) {
      if (!(d[c] > lo && d[c] < hi)) continue;
      const double z = fx * stereo.baseline / d[c];
      const double units = z / depth_unit + 0.5;
      if (units >= 65535.5) continue;
      // the colour camera is color_offset along x: its column is c - fx color_offset / z
      const int cc = static_cast<int>(std::floor(c - d[c] * shift_per_disparity + 0.5));
      if (cc < 0 || cc >= W) continue;
      const uint16_t u = static_cast<uint16_t>(units);
      if (o[cc] == 0 || u < o[cc]) o[cc] = u;
    }
  }
  return out;
}

cv::Mat SimulateStereoDepth(const mjModel* m, mjData* d, Renderer& renderer,
                            const CameraConfig& camera, double fx, uint64_t seed,
                            StereoFrame* frame) {
  // a frame makes some forty 1280x720 images; left to glibc's default, each is mapped and
  // unmapped afresh, and the page faults took a third of the frame's time
  static std::once_flag reuse;
  std::call_once(reuse, [] {
    mallopt(M_MMAP_THRESHOLD, 256 << 20);
    mallopt(M_TRIM_THRESHOLD, 512 << 20);
  });
  const StereoConfig& st = camera.stereo;
  const int left_id = RequireId(m, mjOBJ_CAMERA, mjcf_names::kIrLeft);
  const int right_id = RequireId(m, mjOBJ_CAMERA, mjcf_names::kIrRight);
  const int projector_id = RequireId(m, mjOBJ_CAMERA, mjcf_names::kProjector);
  TT_DEMAND(m->ngeom < 65535);
  StereoFrame local;
  StereoFrame& f = frame ? *frame : local;

  std::vector<uint16_t> geom_id;
  const std::vector<float> albedo_of = IrAlbedos(m, &geom_id);
  auto t0 = std::chrono::steady_clock::now();
  IrView views[2];
  cv::Mat ids, projector_depth;
  for (int i = 0; i < 2; ++i) {
    renderer.RenderDepthAndInstances(d, i == 0 ? left_id : right_id, geom_id, &views[i].depth,
                                     &ids);
    views[i].albedo.create(ids.size(), CV_32FC1);
    for (int r = 0; r < ids.rows; ++r) {
      const uint16_t* id = ids.ptr<uint16_t>(r);
      float* a = views[i].albedo.ptr<float>(r);
      for (int c = 0; c < ids.cols; ++c) a[c] = albedo_of[id[c]];
    }
    views[i].x = i == 0 ? 0.0 : st.baseline;
  }
  renderer.RenderDepthAndInstances(d, projector_id, geom_id, &projector_depth, &ids);
  f.render_s = SecondsSince(t0);

  t0 = std::chrono::steady_clock::now();
  const double cx = CameraIntrinsicsOf(camera).cx;
  const DotPattern pattern(views[0].depth.size(), st.dot_spacing_px, st.dot_sigma_px);
  const uint64_t key = DeriveSeed(seed, static_cast<uint64_t>(RngStream::kDepthNoise));
  const cv::Mat left_signal =
      IrSignal(views[0], projector_depth, pattern, st, fx, cx, DeriveSeed(key, 3));
  const cv::Mat right_signal =
      IrSignal(views[1], projector_depth, pattern, st, fx, cx, DeriveSeed(key, 4));
  const double gain = AutoExposure(left_signal, st);  // both imagers share the exposure
  f.left_ir = ExposeIr(left_signal, gain, st, DeriveSeed(key, 1));
  f.right_ir = ExposeIr(right_signal, gain, st, DeriveSeed(key, 2));
  f.form_s = SecondsSince(t0);

  // search only the disparities the scene can have, inside the D4's range
  t0 = std::chrono::steady_clock::now();
  double z_min = 1e9, z_max = 0;
  for (int r = 0; r < views[0].depth.rows; ++r) {
    const float* z = views[0].depth.ptr<float>(r);
    for (int c = 0; c < views[0].depth.cols; ++c) {
      if (z[c] > 0) z_min = std::min(z_min, double(z[c])), z_max = std::max(z_max, double(z[c]));
    }
  }
  const double fb = fx * st.baseline;
  const int lo =
      std::max(st.disparity_shift_px, static_cast<int>(std::floor(fb / std::max(z_max, 1e-9))) - 2);
  const int hi = std::min(st.disparity_shift_px + st.search_px,
                          static_cast<int>(std::ceil(fb / std::max(z_min, 1e-9))) + 2);
  f.min_disparity = lo;
  f.num_disparities = hi > lo ? 16 * ((hi - lo + 15) / 16) : 0;
  if (f.num_disparities == 0 || lo + f.num_disparities >= camera.width) {
    f.disparity = cv::Mat(views[0].depth.size(), CV_32FC1, cv::Scalar(0));
  } else {
    f.disparity = MatchStereo(f.left_ir, f.right_ir, lo, f.num_disparities, st);
  }
  f.match_s = SecondsSince(t0);
  t0 = std::chrono::steady_clock::now();
  cv::Mat depth = DisparityToColourDepth(f.disparity, fx, st, camera.depth_unit);
  f.register_s = SecondsSince(t0);
  return depth;
}

}  // namespace traytwin::sim

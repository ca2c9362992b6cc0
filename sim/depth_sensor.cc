#include "sim/depth_sensor.h"

#include <array>
#include <cmath>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "common/errors.h"
#include "common/rng.h"

namespace traytwin::sim {
namespace {

// Acklam's rational approximation of the standard normal quantile (relative error 1e-9).
double NormalQuantile(double p) {
  static const double a[] = {-3.969683028665376e+01, 2.209460984245205e+02, -2.759285104469687e+02,
                             1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  static const double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                             6.680131188771972e+01,  -1.328068155288572e+01};
  static const double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                             -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
  static const double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                             3.754408661907416e+00};
  const double lo = 0.02425;
  if (p < lo) {
    const double q = std::sqrt(-2 * std::log(p));
    return (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
           ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  }
  if (p > 1 - lo) return -NormalQuantile(1 - p);
  const double q = p - 0.5, r = q * q;
  return (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
         (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
}

// z in depth units, rounded; 0 for no depth or beyond 16 bits
uint16_t Quantise(double z, double per_unit) {
  if (!(z > 0)) return 0;
  const double u = z * per_unit + 0.5;
  return u >= 65535.5 ? 0 : static_cast<uint16_t>(u);
}

// Nearest integer of a small offset (|x| < 60) without a branch or a libm call: the per-pixel
// loop spent most of its time mispredicting the sign of random offsets.
int RoundOffset(float x) { return static_cast<int>(x + 64.5f) - 64; }

}  // namespace

const std::array<float, 1 << kNormalBits>& NormalTable() {
  static const std::array<float, 1 << kNormalBits> table = [] {
    std::array<float, 1 << kNormalBits> t{};
    for (size_t i = 0; i < t.size(); ++i) t[i] = static_cast<float>(NormalQuantile((i + 0.5) / t.size()));
    return t;
  }();
  return table;
}

double StereoDepthSigma(double z, double fx, const DepthNoiseConfig& noise) {
  return z * z * noise.subpixel_px / (fx * noise.baseline);
}

perception::DepthNoise PerceivedDepthNoise(const CameraConfig& camera) {
  perception::DepthNoise noise;
  noise.depth_unit = camera.depth_unit;
  if (camera.depth_model == DepthModel::kIdeal) {
    noise.subpixel_px = noise.lateral_px = 0;
    return noise;
  }
  noise.baseline = camera.noise.baseline;
  noise.subpixel_px = camera.noise.subpixel_px;
  noise.lateral_px = camera.noise.lateral_px;
  return noise;
}

cv::Mat SimulateDepth(const cv::Mat& depth, const cv::Mat& rgb, const CameraConfig& camera,
                      double fx, uint64_t seed) {
  TT_DEMAND(depth.type() == CV_32FC1);
  TT_DEMAND(rgb.type() == CV_8UC3 && rgb.size() == depth.size());
  const int W = depth.cols, H = depth.rows;
  const double per_unit = 1.0 / camera.depth_unit;
  cv::Mat out(H, W, CV_16UC1);
  if (camera.depth_model == DepthModel::kIdeal) {
    for (int r = 0; r < H; ++r) {
      const float* z = depth.ptr<float>(r);
      uint16_t* o = out.ptr<uint16_t>(r);
      for (int c = 0; c < W; ++c) o[c] = Quantise(z[c], per_unit);
    }
    return out;
  }
  const DepthNoiseConfig& n = camera.noise;
  const auto& normal = NormalTable();
  const uint64_t key = DeriveSeed(seed, static_cast<uint64_t>(RngStream::kDepthNoise));
  const float jump = static_cast<float>(n.edge_jump);
  const double axial_scale = n.subpixel_px / (fx * n.baseline);
  const float lateral = static_cast<float>(n.lateral_px);

  // edges of the exact depth: a step over edge_jump to a 4-neighbour, or no depth there
  cv::Mat edge(H, W, CV_8UC1, cv::Scalar(0));
  for (int r = 0; r < H; ++r) {
    const float* z = depth.ptr<float>(r);
    const float* below = r + 1 < H ? depth.ptr<float>(r + 1) : nullptr;
    uint8_t* e = edge.ptr<uint8_t>(r);
    uint8_t* e_below = below ? edge.ptr<uint8_t>(r + 1) : nullptr;
    for (int c = 0; c + 1 < W; ++c) {
      const bool step = !(z[c] > 0) || !(z[c + 1] > 0) || std::fabs(z[c + 1] - z[c]) > jump;
      e[c] |= step;
      e[c + 1] |= step;
    }
    if (below) {
      for (int c = 0; c < W; ++c) {
        const bool step = !(z[c] > 0) || !(below[c] > 0) || std::fabs(below[c] - z[c]) > jump;
        e[c] |= step;
        e_below[c] |= step;
      }
    }
  }
  // keep a pixel's depth while a 28-bit uniform stays under keep[edge][luminance]
  cv::Mat grey;
  cv::cvtColor(rgb, grey, cv::COLOR_RGB2GRAY);
  uint32_t keep[2][256];
  for (int y = 0; y < 256; ++y) {
    const double p_dark = n.dark_luminance > 0
                              ? n.dark_dropout * std::max(0.0, 1.0 - y / 255.0 / n.dark_luminance)
                              : 0.0;
    for (int e = 0; e < 2; ++e) {
      const double p_keep = (1 - p_dark) * (e ? 1 - n.edge_dropout : 1.0);
      keep[e][y] = static_cast<uint32_t>(std::lround(p_keep * (1u << 28)));
    }
  }

  cv::parallel_for_(cv::Range(0, H), [&](const cv::Range& rows) {
    for (int r = rows.start; r < rows.end; ++r) {
      const uint8_t* e = edge.ptr<uint8_t>(r);
      const uint8_t* y = grey.ptr<uint8_t>(r);
      uint16_t* o = out.ptr<uint16_t>(r);
      for (int c = 0; c < W; ++c) {
        // one 64-bit draw per pixel, the SplitMix64 sequence of the seed at the pixel's index:
        // 12 bits for each normal, 28 for the dropout uniform
        const uint64_t bits =
            SplitMix64(key + 0x9e3779b97f4a7c15ULL * (static_cast<uint64_t>(r) * W + c));
        if ((bits >> 36) >= keep[e[c]][y[c]]) {
          o[c] = 0;
          continue;
        }
        int sr = r, sc = c;
        if (lateral > 0) {
          sc = std::clamp(c + RoundOffset(lateral * normal[bits & kNormalMask]), 0, W - 1);
          sr = std::clamp(r + RoundOffset(lateral * normal[(bits >> 12) & kNormalMask]), 0, H - 1);
        }
        const double z = depth.ptr<float>(sr)[sc];
        o[c] = Quantise(z + axial_scale * z * z * normal[(bits >> 24) & kNormalMask], per_unit);
      }
    }
  });
  return out;
}

}  // namespace traytwin::sim

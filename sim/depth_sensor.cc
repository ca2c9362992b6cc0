#include "sim/depth_sensor.h"

#include <array>
#include <cmath>

#include <opencv2/core/utility.hpp>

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

const std::array<float, 65536>& NormalTable() {
  static const std::array<float, 65536> table = [] {
    std::array<float, 65536> t{};
    for (int i = 0; i < 65536; ++i) t[i] = static_cast<float>(NormalQuantile((i + 0.5) / 65536.0));
    return t;
  }();
  return table;
}

uint16_t Quantise(double z, double unit) {
  if (!(z > 0)) return 0;
  const double u = std::round(z / unit);
  return u > 65535 ? 0 : static_cast<uint16_t>(u);
}

}  // namespace

double StereoDepthSigma(double z, double fx, const DepthNoiseConfig& noise) {
  return z * z * noise.subpixel_px / (fx * noise.baseline);
}

cv::Mat SimulateDepth(const cv::Mat& depth, const cv::Mat& rgb, const CameraConfig& camera,
                      double fx, uint64_t seed) {
  TT_DEMAND(depth.type() == CV_32FC1);
  TT_DEMAND(rgb.type() == CV_8UC3 && rgb.size() == depth.size());
  const int W = depth.cols, H = depth.rows;
  const double unit = camera.depth_unit;
  cv::Mat out(H, W, CV_16UC1);
  if (camera.depth_model == DepthModel::kIdeal) {
    for (int r = 0; r < H; ++r) {
      const float* z = depth.ptr<float>(r);
      uint16_t* o = out.ptr<uint16_t>(r);
      for (int c = 0; c < W; ++c) o[c] = Quantise(z[c], unit);
    }
    return out;
  }
  const DepthNoiseConfig& n = camera.noise;
  const auto& normal = NormalTable();
  const uint64_t key = DeriveSeed(seed, static_cast<uint64_t>(RngStream::kDepthNoise));
  const float jump = static_cast<float>(n.edge_jump);
  const double axial_scale = n.subpixel_px / (fx * n.baseline);

  cv::parallel_for_(cv::Range(0, H), [&](const cv::Range& rows) {
    for (int r = rows.start; r < rows.end; ++r) {
      const float* zrow = depth.ptr<float>(r);
      const uint8_t* crow = rgb.ptr<uint8_t>(r);
      uint16_t* o = out.ptr<uint16_t>(r);
      for (int c = 0; c < W; ++c) {
        // one 64-bit draw per pixel: four 16-bit fields
        const uint64_t bits = SplitMix64(key ^ SplitMix64(static_cast<uint64_t>(r) * W + c));
        const double u_drop = ((bits >> 48) + 0.5) / 65536.0;
        // lateral jitter
        int sr = r, sc = c;
        if (n.lateral_px > 0) {
          sc = std::clamp(c + static_cast<int>(std::lround(n.lateral_px * normal[bits & 0xFFFF])), 0, W - 1);
          sr = std::clamp(r + static_cast<int>(std::lround(n.lateral_px * normal[(bits >> 16) & 0xFFFF])), 0, H - 1);
        }
        const float z = depth.ptr<float>(sr)[sc];
        if (!(z > 0)) {
          o[c] = 0;
          continue;
        }
        // dropout on edges of the exact depth and on dark surfaces
        const float z0 = zrow[c];
        bool edge = !(z0 > 0);
        if (!edge) {
          const float neighbours[4] = {c > 0 ? zrow[c - 1] : z0, c + 1 < W ? zrow[c + 1] : z0,
                                       r > 0 ? depth.ptr<float>(r - 1)[c] : z0,
                                       r + 1 < H ? depth.ptr<float>(r + 1)[c] : z0};
          for (float nz : neighbours) edge = edge || !(nz > 0) || std::fabs(nz - z0) > jump;
        }
        const double luminance =
            (0.2126 * crow[3 * c] + 0.7152 * crow[3 * c + 1] + 0.0722 * crow[3 * c + 2]) / 255.0;
        const double p_dark =
            n.dark_luminance > 0 ? n.dark_dropout * std::max(0.0, 1.0 - luminance / n.dark_luminance)
                                 : 0.0;
        const double p_edge = edge ? n.edge_dropout : 0.0;
        const double p_keep = (1 - p_dark) * (1 - p_edge);
        if (u_drop >= p_keep) {
          o[c] = 0;
          continue;
        }
        const double noisy = z + axial_scale * z * z * normal[(bits >> 32) & 0xFFFF];
        o[c] = Quantise(noisy, unit);
      }
    }
  });
  return out;
}

}  // namespace traytwin::sim

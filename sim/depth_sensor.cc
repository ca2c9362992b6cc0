#include "sim/depth_sensor.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "common/errors.h"
#include "common/rng.h"
#include "perception/window_blend.h"

namespace traytwin::sim {
namespace {

// Acklam's rational approximation of the standard normal quantile (relative error 1e-9).
double NormalQuantile(double p) {
  static const double a[] = {-3.969683028665376e+01, 2.209460984245205e+02,  -2.759285104469687e+02,
                             1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  static const double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                             6.680131188771972e+01, -1.328068155288572e+01};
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

// Index i reflected into [0, n) without repeating the edge (OpenCV's BORDER_REFLECT_101).
int Reflect(int i, int n) {
  if (n == 1) return 0;
  while (i < 0 || i >= n) i = i < 0 ? -i : 2 * (n - 1) - i;
  return i;
}

// Sum over the side x side window around each pixel of `field`, over the square root of the
// window's pixel count: unit-variance white noise becomes unit-variance noise that neighbours
// share. Each output is summed in the same order whatever the thread count.
cv::Mat ShareOverWindow(const cv::Mat& field, int side) {
  const int H = field.rows, W = field.cols, R = side / 2;
  cv::Mat rows(H, W, CV_32FC1), out(H, W, CV_32FC1);
  cv::parallel_for_(cv::Range(0, H), [&](const cv::Range& range) {
    for (int r = range.start; r < range.end; ++r) {
      const float* f = field.ptr<float>(r);
      float* o = rows.ptr<float>(r);
      for (int c = 0; c < W; ++c) {
        float sum = 0;
        for (int j = -R; j <= R; ++j) sum += f[Reflect(c + j, W)];
        o[c] = sum;
      }
    }
  });
  const float scale = 1.0f / static_cast<float>(side);
  cv::parallel_for_(cv::Range(0, H), [&](const cv::Range& range) {
    for (int r = range.start; r < range.end; ++r) {
      float* o = out.ptr<float>(r);
      for (int c = 0; c < W; ++c) o[c] = 0;
      for (int i = -R; i <= R; ++i) {
        const float* f = rows.ptr<float>(Reflect(r + i, H));
        for (int c = 0; c < W; ++c) o[c] += f[c];
      }
      for (int c = 0; c < W; ++c) o[c] *= scale;
    }
  });
  return out;
}

// The exact depth with nearer surfaces widened: a pixel whose nearest depth within Chebyshev
// distance k is nearer than its own by more than `jump` (and not already within k - 1) takes
// that depth with probability clamp(px - (k - 1), 0, 1). No depth counts as infinitely far.
// With `resolved` above 0 (fb, metres x pixels), only where the step is one a window matcher
// resolves, kBlendSpanPx of disparity or more: a smaller one is blended (BlendOverWindow).
cv::Mat Fatten(const cv::Mat& depth, double px, float jump, uint64_t key, double resolved = 0) {
  const int rings = static_cast<int>(std::ceil(px - 1e-9));
  if (rings <= 0) return depth;
  const int H = depth.rows, W = depth.cols;
  const float kFar = std::numeric_limits<float>::infinity();
  cv::Mat z = depth.clone();
  z.setTo(kFar, ~(depth > 0));
  std::vector<cv::Mat> nearest(rings + 1);
  nearest[0] = z;
  const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3));
  for (int k = 1; k <= rings; ++k) {
    cv::erode(nearest[k - 1], nearest[k], kernel, cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
  }
  cv::Mat out = depth.clone();
  cv::parallel_for_(cv::Range(0, H), [&](const cv::Range& range) {
    for (int r = range.start; r < range.end; ++r) {
      const float* own = z.ptr<float>(r);
      float* o = out.ptr<float>(r);
      for (int c = 0; c < W; ++c) {
        for (int k = 1; k <= rings; ++k) {
          const float near = nearest[k].ptr<float>(r)[c];
          if (!(own[c] - near > jump)) continue;
          if (resolved > 0 && !(resolved / near - resolved / own[c] >= perception::kBlendSpanPx))
            break;
          const double p = std::clamp(px - (k - 1), 0.0, 1.0);
          const uint64_t bits =
              SplitMix64(key + 0x9e3779b97f4a7c15ULL * (static_cast<uint64_t>(r) * W + c));
          if ((bits >> 11) * 0x1.0p-53 < p) o[c] = near;
          break;
        }
      }
    }
  });
  return out;
}

// The depth a window matcher reads (DepthNoiseConfig::window_px): each pixel's window's
// disparities fb / z, weighted, averaged where they span less than kBlendSpanPx and the centre
// has depth; elsewhere the centre's own. Only pixels with a depth edge (`edge`: a step over
// edge_jump, or no depth, beside them) within the window are blended: elsewhere the window
// holds one smooth surface, whose mean over it is its centre's. The weights are log-normal,
// exp(s g - s^2 / 2) with g a counter-based normal per pixel and s^2 = 2 ln(texture_px), so
// that a window of n pixels weighs like n / texture_px^2 even ones (E w^2 / (E w)^2 =
// exp(s^2)); 1 with no texture.
cv::Mat BlendOverWindow(const cv::Mat& depth, const cv::Mat& edge, int window, double texture_px,
                        double fb, uint64_t key) {
  if (window <= 1) return depth;
  const int H = depth.rows, W = depth.cols, R = window / 2;
  const double s = texture_px > 1 ? std::sqrt(2 * std::log(texture_px)) : 0.0;
  const auto& normal = NormalTable();
  std::vector<float> weight_of(normal.size());
  for (size_t i = 0; i < normal.size(); ++i)
    weight_of[i] = static_cast<float>(std::exp(s * normal[i] - 0.5 * s * s));
  cv::Mat near_edge;
  cv::dilate(edge, near_edge, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(window, window)));
  cv::Mat disparity(H, W, CV_32FC1), weight(H, W, CV_32FC1);
  cv::parallel_for_(cv::Range(0, H), [&](const cv::Range& rows) {
    for (int r = rows.start; r < rows.end; ++r) {
      const float* z = depth.ptr<float>(r);
      float* d = disparity.ptr<float>(r);
      float* w = weight.ptr<float>(r);
      for (int c = 0; c < W; ++c) {
        const bool seen = z[c] > 0;
        d[c] = seen ? static_cast<float>(fb / z[c]) : 0.0f;
        const uint64_t bits =
            SplitMix64(key + 0x9e3779b97f4a7c15ULL * (static_cast<uint64_t>(r) * W + c));
        w[c] = seen ? weight_of[bits & kNormalMask] : 0.0f;
      }
    }
  });
  cv::Mat out = depth.clone();
  cv::parallel_for_(cv::Range(0, H), [&](const cv::Range& rows) {
    for (int r = rows.start; r < rows.end; ++r) {
      const uint8_t* m = near_edge.ptr<uint8_t>(r);
      const float* d0 = disparity.ptr<float>(r);
      float* o = out.ptr<float>(r);
      for (int c = 0; c < W; ++c) {
        if (!m[c] || !(d0[c] > 0)) continue;
        float lo = INFINITY, hi = 0, sw = 0, swd = 0;
        for (int y = std::max(0, r - R); y <= std::min(H - 1, r + R); ++y) {
          const float* d = disparity.ptr<float>(y);
          const float* w = weight.ptr<float>(y);
          for (int x = std::max(0, c - R); x <= std::min(W - 1, c + R); ++x) {
            if (!(d[x] > 0)) continue;
            lo = std::min(lo, d[x]);
            hi = std::max(hi, d[x]);
            sw += w[x];
            swd += w[x] * d[x];
          }
        }
        if (hi - lo < perception::kBlendSpanPx && swd > 0) o[c] = static_cast<float>(fb * sw / swd);
      }
    }
  });
  return out;
}

}  // namespace

const std::array<float, 1 << kNormalBits>& NormalTable() {
  static const std::array<float, 1 << kNormalBits> table = [] {
    std::array<float, 1 << kNormalBits> t{};
    for (size_t i = 0; i < t.size(); ++i)
      t[i] = static_cast<float>(NormalQuantile((i + 0.5) / t.size()));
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
  // a matcher's samples share their noise and are blended over its window (the stereo model's
  // residuals correlate 0.91, 0.64 and 0.25 at 1, 4 and 8 px: about a box of its window and more)
  const bool stereo = camera.depth_model == DepthModel::kStereo;
  noise.correlation_px = stereo ? camera.stereo.window_px : camera.noise.correlation_px;
  noise.window_px = stereo ? camera.stereo.window_px : camera.noise.window_px;
  return noise;
}

namespace {

// Edges of the exact depth: a step over `jump` to a 4-neighbour, or no depth there (CV_8UC1,
// 1 on an edge).
cv::Mat DepthEdges(const cv::Mat& depth, float jump) {
  const int W = depth.cols, H = depth.rows;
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
  return edge;
}

// keep[edge][luminance]: a pixel keeps its depth while a 28-bit uniform stays under it.
void FillKeep(const DepthNoiseConfig& n, uint32_t keep[2][256]) {
  for (int y = 0; y < 256; ++y) {
    const double p_dark = n.dark_luminance > 0
                              ? n.dark_dropout * std::max(0.0, 1.0 - y / 255.0 / n.dark_luminance)
                              : 0.0;
    for (int e = 0; e < 2; ++e) {
      const double p_keep = (1 - n.dropout) * (1 - p_dark) * (e ? 1 - n.edge_dropout : 1.0);
      keep[e][y] = static_cast<uint32_t>(std::lround(p_keep * (1u << 28)));
    }
  }
}

// The axial noise shared over correlation_px: 12 bits of each pixel's draw (the same draw as
// the pixel loop's), a normal each, shared over the window.
cv::Mat SharedAxialNoise(int H, int W, uint64_t key, int correlation_px) {
  const auto& normal = NormalTable();
  cv::Mat axial;
  axial.create(H, W, CV_32FC1);
  cv::parallel_for_(cv::Range(0, H), [&](const cv::Range& rows) {
    for (int r = rows.start; r < rows.end; ++r) {
      float* a = axial.ptr<float>(r);
      for (int c = 0; c < W; ++c) {
        const uint64_t bits =
            SplitMix64(key + 0x9e3779b97f4a7c15ULL * (static_cast<uint64_t>(r) * W + c));
        a[c] = normal[(bits >> 24) & kNormalMask];
      }
    }
  });
  return ShareOverWindow(axial, correlation_px);
}

}  // namespace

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

  const cv::Mat edge = DepthEdges(depth, jump);
  cv::Mat grey;
  cv::cvtColor(rgb, grey, cv::COLOR_RGB2GRAY);
  uint32_t keep[2][256];
  FillKeep(n, keep);
  // the axial noise: 12 bits of each pixel's draw, shared over correlation_px when above 1
  // (independent noise is drawn in the pixel loop below)
  const bool shared = n.correlation_px > 1;
  const cv::Mat axial = shared ? SharedAxialNoise(H, W, key, n.correlation_px) : cv::Mat();
  const cv::Mat blended =
      BlendOverWindow(depth, edge, n.window_px, n.texture_px, fx * n.baseline,
                      DeriveSeed(key, static_cast<uint64_t>(RngStream::kDepthTexture)));
  const cv::Mat source = Fatten(blended, n.fattening_px, jump,
                                DeriveSeed(key, static_cast<uint64_t>(RngStream::kDepthNoise)),
                                n.window_px > 1 ? fx * n.baseline : 0.0);

  cv::parallel_for_(cv::Range(0, H), [&](const cv::Range& rows) {
    for (int r = rows.start; r < rows.end; ++r) {
      const uint8_t* e = edge.ptr<uint8_t>(r);
      const float* a = shared ? axial.ptr<float>(r) : nullptr;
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
        const double z = source.ptr<float>(sr)[sc];
        const float g = shared ? a[c] : normal[(bits >> 24) & kNormalMask];
        o[c] = Quantise(z + axial_scale * z * z * g, per_unit);
      }
    }
  });
  return out;
}

}  // namespace traytwin::sim

#include "sim/stereo_depth.h"

// The stereo head's matching: SGBM on the two IR images, each normalised by its neighbourhood,
// and the disparity refined to a fraction of a pixel as the D4 does.

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "common/errors.h"

namespace traytwin::sim {
namespace {

// Cubic convolution (Catmull-Rom) of a row at column x, and its slope there.
double CatmullRom(const float* row, int width, double x, double* slope) {
  const int i = static_cast<int>(std::floor(x));
  const double t = x - i;
  auto P = [&](int k) { return double(row[std::clamp(i + k, 0, width - 1)]); };
  const double p0 = P(-1), p1 = P(0), p2 = P(1), p3 = P(2);
  const double c1 = 0.5 * (p2 - p0), c2 = p0 - 2.5 * p1 + 2 * p2 - 0.5 * p3;
  const double c3 = 0.5 * (p3 - p0) + 1.5 * (p1 - p2);
  *slope = c1 + t * (2 * c2 + 3 * t * c3);
  return p1 + t * (c1 + t * (c2 + t * c3));
}

// Subpixel refinement of a disparity image: Gauss-Newton on the window's intensity
// differences, sum (L(x) - R(x - d))^2, with R interpolated by cubic convolution along its row
// (the head is rectified) and its slope that interpolant's derivative. The parabola through
// three matching costs that SGBM fits leans towards whole pixels ("pixel locking"); the D4
// interpolates to 1/32 px. Where the window's matched disparities span less than two pixels
// (one surface) and at least half of it matched, the window is warped by its mean disparity,
// so that each of its pixels is compared at the centre's shift; elsewhere (depth edges) SGBM's
// disparity stays.
void RefineSubpixel(const cv::Mat& left, const cv::Mat& right, int window, cv::Mat* disparity) {
  const int W = left.cols, H = left.rows;
  const cv::Size box(window, window);
  const cv::Mat valid = *disparity > 0;
  cv::Mat valid_f, lo, hi, count;
  valid.convertTo(valid_f, CV_32F, 1.0 / 255);
  const cv::Mat square = cv::getStructuringElement(cv::MORPH_RECT, box);
  cv::erode(disparity->clone().setTo(1e6f, ~valid), lo, square);
  cv::dilate(*disparity, hi, square);
  cv::boxFilter(valid_f, count, CV_32F, box, cv::Point(-1, -1), false);
  const cv::Mat smooth = (count >= 0.5 * window * window) & ((hi - lo) < 2.0f);
  cv::Mat ge_raw(H, W, CV_32FC1), gg_raw(H, W, CV_32FC1), mean, ge, gg;
  for (int round = 0; round < 2; ++round) {
    cv::boxFilter(*disparity, mean, CV_32F, box, cv::Point(-1, -1), false);
    mean /= count;
    cv::parallel_for_(cv::Range(0, H), [&](const cv::Range& rows) {
      for (int r = rows.start; r < rows.end; ++r) {
        const float* d = disparity->ptr<float>(r);
        const float* m = mean.ptr<float>(r);
        const uint8_t* s = smooth.ptr<uint8_t>(r);
        const float* l = left.ptr<float>(r);
        const float* R = right.ptr<float>(r);
        float* a = ge_raw.ptr<float>(r);
        float* b = gg_raw.ptr<float>(r);
        const float* k = count.ptr<float>(r);
        for (int c = 0; c < W; ++c) {
          // a pixel with no match of its own is compared at its neighbours' mean disparity, and
          // left out where it has none: every window's sums are over plausible correspondences
          const double shift = s[c] || !(d[c] > 0) ? m[c] : d[c];
          if (!(k[c] > 0) || !(shift > 0)) {
            a[c] = b[c] = 0;
            continue;
          }
          double slope = 0;
          const double value = CatmullRom(R, W, c - shift, &slope);
          a[c] = static_cast<float>(slope * (l[c] - value));
          b[c] = static_cast<float>(slope * slope);
        }
      }
    });
    cv::boxFilter(ge_raw, ge, CV_32F, box, cv::Point(-1, -1), false);
    cv::boxFilter(gg_raw, gg, CV_32F, box, cv::Point(-1, -1), false);
    for (int r = 0; r < H; ++r) {
      float* d = disparity->ptr<float>(r);
      const float* m = mean.ptr<float>(r);
      const uint8_t* s = smooth.ptr<uint8_t>(r);
      const float* a = ge.ptr<float>(r);
      const float* b = gg.ptr<float>(r);
      for (int c = 0; c < W; ++c) {
        if (!(d[c] > 0) || !s[c]) continue;
        // L - R(x - d - delta) ~ L - R(x - d) + g delta: delta = -sum(g e) / sum(g g)
        const float delta = b[c] > 1e-6f ? std::clamp(-a[c] / b[c], -0.5f, 0.5f) : 0.0f;
        d[c] = m[c] + delta;
      }
    }
  }
}

// Mean and variance of each pixel's side x side window.
void WindowMoments(const cv::Mat& x, int side, cv::Mat* mean, cv::Mat* variance) {
  cv::Mat mean_sq;
  cv::boxFilter(x, *mean, CV_32F, cv::Size(side, side));
  cv::boxFilter(x.mul(x), mean_sq, CV_32F, cv::Size(side, side));
  *variance = mean_sq - mean->mul(*mean);
}

}  // namespace

cv::Mat MatchStereo(const cv::Mat& left, const cv::Mat& right, int min_disparity,
                    int num_disparities, const StereoConfig& stereo) {
  TT_DEMAND(left.type() == CV_16UC1 && right.type() == CV_16UC1 && left.size() == right.size());
  TT_DEMAND(num_disparities > 0 && num_disparities % 16 == 0);
  const int w = stereo.window_px;
  const double e_per_dn = stereo.full_well_e / kIrFullScale;
  // read noise and the 10-bit quantisation, DN^2; shot noise adds mean / e_per_dn
  const double read_dn2 = std::pow(stereo.read_noise_e / e_per_dn, 2) + 1.0 / 12;

  // The D4 matches census transforms, which compare each pixel with its neighbours and so see
  // a dark surface's texture as a bright one's. SGBM compares intensities: it is given each
  // image normalised by the mean and spread of a neighbourhood (normalise_px) smaller than the
  // matching window, so that a dark part next to bright tray still counts with its own texture.
  // The spread is floored at 3 sigma of the sensor noise at that mean: noise alone is no
  // texture, and unfloored the gaps between dots, blown up to unit variance, pulled the
  // disparity of the windows around them.
  auto Normalised = [&](const cv::Mat& image, cv::Mat* normalised, cv::Mat* mean_out,
                        cv::Mat* variance_out) {
    cv::Mat x;
    image.convertTo(x, CV_32F);
    cv::Mat& mean = *mean_out;
    cv::Mat& variance = *variance_out;
    WindowMoments(x, stereo.normalise_px, &mean, &variance);
    normalised->create(image.size(), CV_32FC1);
    cv::Mat out(image.size(), CV_8UC1);
    for (int r = 0; r < image.rows; ++r) {
      const float* v = x.ptr<float>(r);
      const float* m = mean.ptr<float>(r);
      const float* s2 = variance.ptr<float>(r);
      float* n = normalised->ptr<float>(r);
      uint8_t* o = out.ptr<uint8_t>(r);
      for (int c = 0; c < image.cols; ++c) {
        const double spread2 = std::max(0.0f, s2[c]) + 9 * (m[c] / e_per_dn + read_dn2);
        n[c] = static_cast<float>((v[c] - m[c]) / std::sqrt(spread2));
        o[c] = cv::saturate_cast<uint8_t>(128 + 32 * n[c]);
      }
    }
    return out;
  };
  cv::Mat left_n, right_n, mean, variance, right_mean, right_variance;
  const cv::Mat left8 = Normalised(left, &left_n, &mean, &variance);
  const cv::Mat right8 = Normalised(right, &right_n, &right_mean, &right_variance);
  // P1, P2: the smoothness penalties OpenCV recommends for one channel; disp12MaxDiff 1 is the
  // left-right check; no speckle filter (the D4 reports what it matched)
  cv::Ptr<cv::StereoSGBM> sgbm =
      cv::StereoSGBM::create(min_disparity, num_disparities, w, 8 * w * w, 32 * w * w, 1, 63,
                             stereo.uniqueness_percent, 0, 0, cv::StereoSGBM::MODE_SGBM);
  cv::Mat raw;
  sgbm->compute(left8, right8, raw);

  // texture: the variance of the neighbourhood the intensities were normalised in must exceed
  // what noise alone gives at its mean, by the 3 sigma bound of a variance estimated from n
  // samples; where it does not, the normalised image holds only noise to match
  const double n = double(stereo.normalise_px) * stereo.normalise_px;
  const double bound = 1 + 3 * std::sqrt(2 / (n - 1));
  cv::Mat disparity(left.size(), CV_32FC1, cv::Scalar(0));
  for (int r = 0; r < left.rows; ++r) {
    const int16_t* d = raw.ptr<int16_t>(r);
    const float* m = mean.ptr<float>(r);
    const float* s2 = variance.ptr<float>(r);
    float* out = disparity.ptr<float>(r);
    for (int c = 0; c < left.cols; ++c) {
      if (d[c] < min_disparity * 16 || d[c] <= 0) continue;
      const double noise = m[c] / e_per_dn + read_dn2;
      if (s2[c] * n / (n - 1) <= bound * noise) continue;
      out[c] = d[c] / 16.0f;
    }
  }
  RefineSubpixel(left_n, right_n, w, &disparity);
  return disparity;
}

}  // namespace traytwin::sim

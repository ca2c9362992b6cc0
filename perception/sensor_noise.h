#pragma once
/// The depth sensor's noise as perception models it: an active-IR stereo camera such as the
/// Intel RealSense D415, whose depth error grows with the square of the distance. Every
/// threshold perception derives for a cell (cell_thresholds.h) starts from these figures at the
/// depth of each hole.

#include <algorithm>
#include <cmath>

namespace traytwin::perception {

/// The share of a Gaussian's samples within `k` standard deviations of its mean, erf(k / sqrt 2).
inline double ShareWithinSigmas(double k) { return std::erf(k / std::sqrt(2.0)); }

/// The RMS of a zero-mean Gaussian of standard deviation `sigma` over its samples within `limit`
/// of the mean: sigma sqrt(1 - 2 a phi(a) / erf(a / sqrt 2)), a = limit / sigma.
inline double TruncatedRms(double sigma, double limit) {
  if (!(sigma > 0)) return 0.0;
  const double a = limit / sigma;
  const double within = ShareWithinSigmas(a);
  if (!(within > 0)) return 0.0;
  const double phi = std::exp(-0.5 * a * a) / std::sqrt(2 * M_PI);
  return sigma * std::sqrt(std::max(0.0, 1 - 2 * a * phi / within));
}

struct DepthNoise {
  /// Stereo baseline, metres (D415: 55 mm).
  double baseline = 0.055;
  /// Standard deviation of the disparity, pixels (D415 tuned: 0.08). 0: no stereo noise.
  double subpixel_px = 0.08;
  /// Standard deviation of a depth sample's position in the image, pixels.
  double lateral_px = 0.3;
  /// Quantisation step of the depth image, metres.
  double depth_unit = 0.0001;
  /// Side of the window over which neighbouring samples share their depth noise, pixels (a
  /// stereo matcher's window; 1: independent per pixel).
  double correlation_px = 1;
  /// Side of the window a matcher finds each sample's disparity over, pixels: a part about as
  /// wide reads as if drawn toward what surrounds it (window_blend.h). 1: no blend.
  double window_px = 1;

  /// The standard deviation all samples of a patch `extent_px` across share, over a sample's
  /// own: with a box window of side W, samples k px apart share 1 - k / W of their noise; over
  /// the pairs of a patch of side a that averages g = 1 - a / (3 W) for a <= W and
  /// W / a - W^2 / (3 a^2) beyond, on each image axis, so the patch's mean error has a variance
  /// of g^2 of a sample's, and a standard deviation of g. 0 for independent samples.
  double SharedShare(double extent_px) const {
    const double W = correlation_px;
    if (!(W > 1)) return 0.0;
    const double a = std::max(extent_px, 0.0);
    return a <= W ? 1 - a / (3 * W) : W / a - W * W / (3 * a * a);
  }

  /// Standard deviation of planar depth at depth `z` (metres) for a focal length of `fx`
  /// pixels: z^2 subpixel / (fx baseline), the stereo depth RMS error of Intel's D400-series
  /// tuning guide, with the depth image's quantisation added in quadrature.
  double AxialSigma(double z, double fx) const {
    const double stereo = baseline > 0 ? z * z * subpixel_px / (fx * baseline) : 0.0;
    return std::sqrt(stereo * stereo + depth_unit * depth_unit / 12);
  }
  /// Metres one pixel spans at depth `z`.
  static double Footprint(double z, double fx) { return z / fx; }
  /// Standard deviation of a sample's position across the line of sight at depth `z`: the
  /// lateral jitter and the pixel's own width (a uniform pixel has sigma 1/sqrt(12) pixel).
  double LateralSigma(double z, double fx) const {
    return Footprint(z, fx) * std::sqrt(lateral_px * lateral_px + 1.0 / 12);
  }
};

}  // namespace traytwin::perception

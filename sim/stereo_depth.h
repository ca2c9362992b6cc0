#pragma once
/// The `stereo` depth model: depth computed the way an active-IR stereo camera such as the
/// Intel RealSense D415 computes it, rather than drawn from a noise formula.
///
/// The head (camera.stereo) has two IR imagers `baseline` apart, a dot projector between them
/// and the colour camera beside the left imager, all on the colour camera's x axis with its
/// orientation and intrinsics, so the IR pair comes rectified. Per frame:
///  1. the scene is rendered from both imagers and from the projector (planar depth and geom);
///  2. each imager pixel gets the IR it would read: the projector's dot pattern where the
///     projector sees the surface (none in its shadow), falling off with the square of the
///     distance to the projector and with the cosine of the incidence angle, plus uniform
///     ambient IR, times the surface's IR albedo (its colour's luminance: dark parts return
///     little);
///  3. the pattern's light carries the laser's speckle (`speckle_contrast`, per pixel, different
///     in each imager); auto-exposure puts the left image's 99th percentile at `exposure_level`
///     of full scale; each pixel gets shot noise (Poisson, as a normal) and read noise in
///     electrons and is read out in 10 bits;
///  4. matching: each image normalised in `normalise_px` neighbourhoods (standing for the D4's
///     census, which counts a dark surface's texture as much as a bright one's), semi-global
///     matching (OpenCV's StereoSGBM, `window_px` window, left-right consistency within 1 px,
///     uniqueness), a texture check (a neighbourhood whose intensity variance is not above what
///     the sensor noise alone gives at its mean, by a 3 sigma chi-square bound, has nothing to
///     match and gets no depth, as the D4's texture threshold drops it) and a subpixel
///     refinement by Gauss-Newton on the window's intensities (SGBM's cost parabola leans
///     towards whole pixels);
///  5. disparity d gives z = fx * baseline / d in the left imager, only for d inside the D4's
///     search range [shift, shift + search_px); the depth is moved into the colour camera's
///     frame pixel by pixel, the nearest depth winning, as the SDK's aligned stream is.
/// Everything is deterministic for a seed: the noise is counter-based per pixel, SGBM runs on one
/// thread and the rest works pixel by pixel.

#include <mujoco/mujoco.h>

#include <cstdint>
#include <opencv2/core.hpp>
#include <utility>
#include <vector>

#include "sim/renderer.h"
#include "sim/scene.h"

namespace traytwin::sim {

/// The projector's dot pattern: Gaussian spots at pseudo-random places over its image, one per
/// spacing_px^2 pixels on average, as an imager pixel integrates it (the spot's variance plus a
/// pixel's, 1/12, on each axis). The pattern is the device's: it depends on nothing but its
/// arguments. Its rows are the imagers' rows (the head is rectified), so it is evaluated at a
/// continuous column of a whole row.
class DotPattern {
 public:
  DotPattern(cv::Size size, double spacing_px, double sigma_px);
  /// Irradiance at column u (continuous) of row `row`, relative to a spot's peak.
  double At(double u, int row) const;
  /// The mean over the image.
  double mean() const { return mean_; }

 private:
  std::vector<std::vector<std::pair<float, float>>>
      rows_;  // per row: (column, row weight), by column
  double k_ = 0, reach_ = 0, mean_ = 0;
};

/// One view of the IR head: planar depth (CV_32FC1 metres, 0 where nothing), the IR albedo at
/// each pixel (CV_32FC1, 0-1) and the view's position along x from the left imager.
struct IrView {
  cv::Mat depth;
  cv::Mat albedo;
  double x = 0;
};

/// Noiseless IR at each pixel of `view`, relative to what an albedo-1 surface facing the
/// projector at 1 m reads at the pattern's mean (CV_32FC1). `projector_depth` is the
/// projector's planar depth over the same image size. The pattern's light carries the laser's
/// speckle, counter-based on (speckle_key, pixel).
cv::Mat IrSignal(const IrView& view, const cv::Mat& projector_depth, const DotPattern& pattern,
                 const StereoConfig& stereo, double fx, double cx, uint64_t speckle_key);

/// Auto-exposure: the gain that puts the 99th percentile of the signal where there is a surface
/// at `stereo.exposure_level` of full scale.
double AutoExposure(const cv::Mat& signal, const StereoConfig& stereo);

/// The full scale of the imagers' 10-bit readout, DN.
inline constexpr int kIrFullScale = 1023;

/// The 10-bit image (CV_16UC1, 0-1023) an imager reads for `signal` at `gain`: shot and read
/// noise, counter-based on (key, pixel).
cv::Mat ExposeIr(const cv::Mat& signal, double gain, const StereoConfig& stereo, uint64_t key);

/// Disparity of each left-image pixel (CV_32FC1 pixels, 0 where none) searched over
/// [min_disparity, min_disparity + num_disparities); num_disparities a multiple of 16.
/// `left`, `right`: the 10-bit images of ExposeIr.
cv::Mat MatchStereo(const cv::Mat& left, const cv::Mat& right, int min_disparity,
                    int num_disparities, const StereoConfig& stereo);

/// Depth in the colour camera's image (CV_16UC1 in depth units, 0 where none) of a left
/// disparity image; disparities outside the D4's search range give none.
cv::Mat DisparityToColourDepth(const cv::Mat& disparity, double fx, const StereoConfig& stereo,
                               double depth_unit);

/// What one stereo frame went through, for inspection.
struct StereoFrame {
  cv::Mat left_ir, right_ir;  ///< CV_16UC1, 10-bit
  cv::Mat disparity;          ///< CV_32FC1, left image, pixels
  int min_disparity = 0, num_disparities = 0;
  double render_s = 0, form_s = 0, match_s = 0, register_s = 0;
};

/// Depth in the colour camera's image (CV_16UC1, camera.depth_unit) of the model's current
/// state, through the stereo head (the model must hold its cameras: BuildMjcf with
/// depth_model stereo). `fx`: the colour camera's, in pixels.
cv::Mat SimulateStereoDepth(const mjModel* m, mjData* d, Renderer& renderer,
                            const CameraConfig& camera, double fx, uint64_t seed,
                            StereoFrame* frame = nullptr);

}  // namespace traytwin::sim

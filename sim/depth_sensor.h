#pragma once
/// The depth camera's sensor model: turns the renderer's exact depth into what an active-IR
/// stereo camera such as the Intel RealSense D415 reports, as a 16-bit image in depth units.
///
/// `ideal`: depth quantised to the depth unit, nothing else.
/// `d415`, per pixel, in this order:
///  - fattening (fattening_px, off by default): a pixel within k px (Chebyshev) of a surface
///    nearer by more than edge_jump takes that surface's depth with probability
///    clamp(fattening_px - (k - 1), 0, 1), as a matcher's window widens near objects;
///  - lateral jitter: the sample is taken from a pixel offset by N(0, lateral_px) in u and v,
///    which frays depth edges the way stereo matching windows do;
///  - dropout: no depth (0) with probability edge_dropout on depth edges (a neighbour more than
///    edge_jump nearer or farther, or missing) and with probability
///    dark_dropout * (1 - luminance / dark_luminance) on dark surfaces, which return little of
///    the projector's IR pattern (luminance: the colour image's grey level, 0-1);
///  - dropout anywhere with probability `dropout` (a matcher's uniqueness and left-right checks);
///  - axial noise N(0, sigma_z) with sigma_z = z^2 * subpixel_px / (fx * baseline), the stereo
///    depth RMS error of Intel's D400-series tuning guide; with correlation_px W above 1 the
///    per-pixel normals are summed over the W x W window around each pixel and divided by W, so
///    each sample keeps sigma_z and samples k px apart share 1 - k / W of it (per axis);
///  - quantisation to depth_unit; depths beyond the 16-bit range become 0.
/// Random numbers are counter-based on (seed, pixel), so the image is the same for a seed
/// whatever the thread count. Normals come from a 4096-entry inverse-CDF table (|z| <= 3.5).

#include <array>
#include <cstdint>
#include <opencv2/core.hpp>

#include "perception/sensor_noise.h"
#include "sim/scene.h"

namespace traytwin::sim {

/// `depth`: CV_32FC1 metres (0 = nothing); `rgb`: CV_8UC3 of the same size; `fx` in pixels.
/// Returns CV_16UC1 in units of camera.depth_unit (0 = no depth).
cv::Mat SimulateDepth(const cv::Mat& depth, const cv::Mat& rgb, const CameraConfig& camera,
                      double fx, uint64_t seed);

/// Standard normal quantiles at (i + 0.5) / 4096: a normal from 12 random bits. 16 KB stays in
/// the L1 cache, where a finer table missed on every pixel.
inline constexpr int kNormalBits = 12;
inline constexpr uint64_t kNormalMask = (1u << kNormalBits) - 1;
const std::array<float, 1 << kNormalBits>& NormalTable();

/// Axial standard deviation of the d415 model at depth z (metres).
double StereoDepthSigma(double z, double fx, const DepthNoiseConfig& noise);

/// The noise perception should assume for `camera`'s depth: the d415 model's figures, or only
/// the depth unit's quantisation for the ideal model.
perception::DepthNoise PerceivedDepthNoise(const CameraConfig& camera);

}  // namespace traytwin::sim

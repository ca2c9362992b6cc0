#pragma once
/// A depth-camera test bench: a flat board facing the camera at a set distance, optionally
/// with parts standing on it towards the camera and a bar between the head and the board, and
/// the measurements a depth camera's datasheet and Intel's D400 tuning guide use:
///  - plane-fit RMS: the RMS distance of the samples in the central region of interest from
///    their least-squares plane (the guide's "RMS error", expected z^2 subpixel / (fx b));
///  - fill rate: the share of the region's pixels that have depth (the guide's definition);
///  - noise correlation: the correlation of the plane-fit residuals of samples k pixels apart
///    along a row or a column, which a matcher's window makes neighbours share;
///  - on parts: the fill rate on the parts and on the board around them, the edge fattening
///    (pixels outside a part's true outline that report the part's depth, per pixel of outline,
///    less the share that noise alone puts there, measured on the board farther out) and the
///    depth samples across a part (the most along a row through it).
/// The bench is built from a cell's camera, part and tray colour, so the figures are those of
/// the cell's own sensor, part and surface.

#include <Eigen/Core>
#include <array>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "sim/scene.h"
#include "sim/stereo_depth.h"

namespace traytwin::sim {

struct BenchTarget {
  /// Planar distance from the colour camera to the board.
  double distance = 1.0;
  Eigen::Vector3d board_color{0.62, 0.64, 0.66};
  /// The board turned about the image's y axis through its centre (0: facing the camera). A
  /// few degrees spread the disparity over all subpixel phases, as a wall that is not quite
  /// square to the camera does.
  double board_yaw = 0;
  /// Parts: upright cylinders on the board, centred at these (x, y) in the colour camera's
  /// image axes (x right, y down), metres at the board.
  std::vector<Eigen::Vector2d> parts;
  double part_radius = 0.005;
  /// How far a part stands out of the board towards the camera.
  double part_height = 0.015;
  Eigen::Vector3d part_color{0.07, 0.07, 0.08};
  /// A bar along the image's y axis, `bar_width` wide in x, centred at (bar_x, bar_distance)
  /// from the colour camera (x along the image's x axis, distance along the optical axis).
  std::optional<double> bar_x;
  double bar_distance = 0.5;
  double bar_width = 0.008;
};

/// The bench's MJCF: the camera (and the stereo head's views when camera.depth_model is
/// stereo) looking straight at the board.
std::string BenchMjcf(const CameraConfig& camera, const BenchTarget& target);

/// One bench frame through the camera's depth model.
struct BenchFrame {
  cv::Mat depth;        ///< CV_16UC1, camera.depth_unit
  cv::Mat truth;        ///< exact planar depth, CV_32FC1 metres
  cv::Mat parts;        ///< CV_16UC1: 1 + part index where the colour camera sees a part, else 0
  double sensor_s = 0;  ///< the depth model's time (for stereo: with its renders)
  StereoFrame stereo;   ///< the IR pair and disparity (stereo model only)
};

/// Renders the bench in a current OpenGL context.
BenchFrame RenderBench(const CameraConfig& camera, const BenchTarget& target, uint64_t seed);

struct PlaneFigures {
  double rms = 0;        ///< metres
  double fill_rate = 0;  ///< 0-1
  double bias = 0;       ///< mean depth minus the board's, metres
  /// Correlation of the residuals of samples kNoiseLags[i] pixels apart (rows and columns).
  std::array<double, 4> correlation{};
};

/// The pixel offsets the noise correlation is measured at.
inline constexpr std::array<int, 4> kNoiseLags = {1, 2, 4, 8};

/// Plane fit and fill rate over the central `roi_fraction` of the image (each side).
PlaneFigures MeasurePlane(const BenchFrame& frame, double depth_unit, double fx,
                          double roi_fraction = 0.4);

struct PartFigures {
  double part_fill_rate = 0;   ///< share of the parts' pixels with depth
  double board_fill_rate = 0;  ///< share of the board's pixels within 3 radii of a part with depth
  /// Mean over parts of the board pixels within a part's radius of its outline that report the
  /// part's depth, per pixel of outline, less what the rate of such pixels between two and
  /// three radii out (noise alone: no window reaches there) predicts.
  double edge_fattening_px = 0;
  double samples_across = 0;   ///< mean over parts of the most samples along a row
  int samples_across_max = 0;  ///< the most over all parts
  int parts = 0;
};

PartFigures MeasureParts(const BenchFrame& frame, const BenchTarget& target, double depth_unit,
                         double fx);

/// The same figures on a cell's own frame: fill rates on the parts and on the tray's top face,
/// and how far the parts' depth samples lie from the exact depth (`truth`, CV_32FC1 metres, the
/// ideal model's frame of the same cell and seed).
struct CellFrameFigures {
  double part_fill_rate = 0;
  double tray_fill_rate = 0;  ///< pixels whose exact depth lies on the tray's top face
  double part_error_p50 = 0;  ///< |depth - exact| over the parts' samples, metres
  double part_error_p90 = 0;
  double part_within_3_sigma = 0;  ///< share within 3 sigma of Intel's formula at its depth
};

/// `depth`: CV_16UC1 in `depth_unit`; `parts`: the frame's instance mask; the tray's top face
/// in the camera frame is the plane n . x = offset (n unit, towards the camera).
/// `intel`: the noise figures whose 3 sigma the parts' samples are counted within.
CellFrameFigures MeasureCellFrame(const cv::Mat& depth, const cv::Mat& truth, const cv::Mat& parts,
                                  double depth_unit, double fx, const DepthNoiseConfig& intel,
                                  const Eigen::Vector3d& n, double offset);

/// A grid of parts around the image centre, `spacing` apart, rows x cols.
std::vector<Eigen::Vector2d> PartGrid(int rows, int cols, double spacing);

}  // namespace traytwin::sim

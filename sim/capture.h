#pragma once
/// One RGB-D frame of a cell as the camera sees it, with the ground truth to score perception
/// against and the tray prior a perception pipeline may use.

#include "perception/frame.h"
#include "perception/ground_truth.h"
#include "perception/tray_prior.h"
#include "sim/cell.h"
#include "sim/renderer.h"
#include "sim/settle.h"
#include "sim/stereo_depth.h"

namespace traytwin::sim {

struct CaptureTiming {
  double rgb = 0;         ///< colour pass, seconds
  double depth_mask = 0;  ///< segmentation pass: depth and instance mask
  double sensor = 0;      ///< depth sensor model
  double truth = 0;       ///< ground truth, with the visibility passes
};

/// A part's whole silhouette, as if neither the tray nor other parts hid any of it.
struct Silhouette {
  cv::Rect box;  ///< pixels; empty when the part is out of view
  cv::Mat mask;  ///< CV_8UC1 over `box`, non-zero on the part
};

struct Capture {
  perception::Frame frame;
  perception::GroundTruth truth;
  perception::TrayPrior tray;
  CaptureTiming timing;
  std::vector<Silhouette> silhouettes;  ///< per part, with `with_silhouettes` only
  StereoFrame stereo;                   ///< IR pair and disparity, stereo depth model only
};

/// Renders the cell's RGB-D camera in its current state. `settle` (optional) marks parts that
/// did not come to rest or left their hole in the ground truth. `with_truth` false skips the
/// ground truth and its visibility passes (for benchmarks and perception-only loops);
/// `with_silhouettes` keeps each part's whole silhouette from those passes (for datasets).
Capture CaptureFrame(Cell& cell, Renderer& renderer, const SettleReport* settle = nullptr,
                     bool with_truth = true, bool with_silhouettes = false);

/// Moves the camera pose and the tray prior by the scene's calibration errors (what perception
/// believes; identity when the errors are 0).
void ApplyCalibrationError(const Scene& scene, Eigen::Isometry3d* X_WC,
                           perception::TrayPrior* tray);

/// The tray prior of a cell's layout: the true hole positions.
perception::TrayPrior TrayPriorOf(const Scene& scene, const Layout& layout);

}  // namespace traytwin::sim

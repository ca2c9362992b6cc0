#pragma once
/// Segmentation by where each part can be (grouping: volumes). A part stands in its hole, so
/// whatever of it the camera sees lies in the hole's reachable volume: within the hole's radius
/// of its axis at the tray's top, widening by tan(max lean) with height, up to the highest point
/// a leaning part reaches. Each depth sample of the crop, moved along its line of sight within
/// three standard deviations of the sensor's noise, either can lie in a hole's volume or not;
/// no distance between neighbouring samples is involved, so the split holds however noisy the
/// depth is. Samples two volumes share (parts leaning toward each other, a neighbour's top over
/// an empty hole) go to the part whose first cylinder fit, from the samples only its own volume
/// holds, explains them; where neither part has such a fit, to the hole whose volume they lie
/// deeper in.

#include <vector>

#include "perception/cell_thresholds.h"
#include "perception/segmentation.h"

namespace traytwin::perception {

/// One segment per hole of `tray` (row-major), from the crop's samples in `points`; each
/// hole's clearance and noise from `thresholds` (one per hole).
std::vector<HoleSegment> SegmentByVolumes(const Frame& frame, const TrayPrior& tray,
                                          const PartDims& part, double max_lean,
                                          const TrayPointImage& points,
                                          const std::vector<Detection>& detections,
                                          const std::vector<int>& detection_hole,
                                          const SegmentationOptions& options,
                                          const std::vector<HoleThresholds>& thresholds);

/// How deep `p_T` (tray frame), moved along its line of sight `ray_T` (unit) by up to
/// `along`, can lie inside the volume of a hole centred at `centre_T` of `radius` widening by
/// `lean_tan` with height, allowing `across` of sideways noise: positive inside (metres),
/// negative outside.
double VolumeDepth(const Eigen::Vector3d& p_T, const Eigen::Vector3d& ray_T,
                   const Eigen::Vector2d& centre_T, double radius, double lean_tan, double along,
                   double across);

}  // namespace traytwin::perception

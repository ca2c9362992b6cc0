#pragma once
/// poses.json: what perception concluded about every hole of a frame.
///
/// {"detector": "...", "model": {"radius", "length", "mesh"},
///  "parts": [{"hole": [r, c], "found", "detected", "status", "reason", "points",
///             "grasp_W", "closing_W", "axis_W", "X_WP", "tilt_deg", "yaw_rad",
///             "grasp_width_mm", "posed_by", "outline_rms_px", "rmse_mm", "inlier_fraction",
///             "icp_iterations", "icp_stop", "ray_shift_mm", "grasp_sigma_mm": [along the closing
///             direction, across it, vertical], "axis_sigma_deg", "grasp_clearance_mm",
///             "thresholds": {keys that differ from the frame's}}],
///  "sensor": {"baseline_mm", "subpixel_px", "lateral_px", "correlation_px", "window_px",
///  "depth_unit_mm"}, "thresholds": {the cell at the tray's centre and the thresholds there,
///  cell_thresholds.h}, "tray": {"localised", "reference" (tray | camera), "X_WC", "X_WT" (the
///  poses perception used),
///           "found", "reason", "X_CT", "correction_mm", "correction_deg", "position_sigma_mm",
///           "rotation_sigma_deg", "plane_points", "plane_rms_mm", "rim_points",
///           "outline_points", "edge_rms_px"},
///  "detections": [{"box": [x0, y0, x1, y1], "score", "hole": [r, c] or null}],
///  "timing_ms": {"total", "detection", "segmentation", "coarse", "icp", "silhouette", "grasp"}}
/// Pose keys are null unless status is "ok"; no value is ever NaN.

#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "perception/pipeline.h"

namespace traytwin::io {

/// The thresholds of poses.json: lengths in millimetres, keys named with their unit
/// (`surface_clearance_mm`).
nlohmann::json ThresholdsToJson(const perception::HoleThresholds& t);
/// The keys of `t` whose values differ from `frame`'s by more than 1 % (for per-hole output).
nlohmann::json ThresholdsDifferingFrom(const perception::HoleThresholds& t,
                                       const perception::HoleThresholds& frame);

/// The content of poses.json.
nlohmann::json PosesJson(const perception::FrameResult& result, const perception::TrayPrior& tray,
                         const std::string& detector, const PartDims& part,
                         const std::string& mesh_path);
void WritePoses(const std::string& path, const perception::FrameResult& result,
                const perception::TrayPrior& tray, const std::string& detector,
                const PartDims& part, const std::string& mesh_path);

/// What evaluation needs back from a poses.json.
struct PosesFile {
  std::string detector;
  PartDims part;
  std::string mesh_path;  ///< empty for a cylinder
  std::vector<perception::PartResult> parts;
  std::vector<perception::Detection> detections;  ///< boxes and scores only
  std::map<std::string, double> timing_ms;
  /// The tray relative to the camera as the frame showed it, when it was found.
  std::optional<Eigen::Isometry3d> X_CT;
};

/// Throws InputError naming the file and the dotted key (`parts[3].hole`) for anything missing,
/// malformed or impossible: a hole outside `tray` (when given; any row and column below
/// kMaxTraySide otherwise) or listed twice, an unknown status, status ok without its pose, a
/// pose that is not rigid, an axis that is not a unit vector, a number that is not finite.
PosesFile ReadPoses(const std::string& path, const perception::TrayPrior* tray = nullptr);

/// The same content as writing `result` and reading it back, without the file.
PosesFile PosesOf(const perception::FrameResult& result, const std::string& detector,
                  const PartDims& part, const std::string& mesh_path = "");

}  // namespace traytwin::io

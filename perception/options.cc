#include "perception/options.h"

#include <cmath>

namespace traytwin::perception {

using yaml::FieldVisitor;
using yaml::Unit;

void ClassicalDetectorOptions::Fields(FieldVisitor& v) {
  v.Enum("polarity", &polarity, {"auto", "dark", "bright"},
         "part darker or brighter than the tray (auto: from the frame)");
  v.Integer("open_radius_px", &open_radius_px, {0, 10}, "opening that removes specks");
  v.Number("min_area_ratio", &min_area_ratio, Unit::kNone, {0, 100},
           "smallest blob, in expected part areas");
  v.Number("max_area_ratio", &max_area_ratio, Unit::kNone, {0, 100},
           "largest blob, in expected part areas");
}

void OracleDetectorOptions::Fields(FieldVisitor& v) {
  v.Number("miss_rate", &miss_rate, Unit::kNone, {0, 1}, "probability a part is not detected");
  v.Number("false_positives", &false_positives, Unit::kNone, {0, 1000},
           "expected false boxes per frame");
  v.Number("jitter_px", &jitter_px, Unit::kPixel, {0, 100}, "box edge jitter (standard deviation)");
  v.Number("scale_error", &scale_error, Unit::kNone, {0, 1}, "relative box size error (std)");
  v.Flag("masks", &masks, "pass the ground-truth masks on with the boxes");
}

void OnnxDetectorOptions::Fields(FieldVisitor& v) {
  v.Text("model", &model, ".onnx file, its .json beside it (working folder, then assets/)");
  v.Integer("input_width", &input_width, {16, 8192}, "network input width, pixels");
  v.Integer("input_height", &input_height, {16, 8192}, "network input height, pixels");
  v.Number("score_threshold", &score_threshold, Unit::kNone, {0, 1}, "lowest score of a box kept");
  v.Number("nms_threshold", &nms_threshold, Unit::kNone, {0, 1},
           "IoU above which the weaker box goes");
  v.Integer("max_detections", &max_detections, {1, 100000}, "most boxes per frame");
  v.Number("mask_dark_threshold", &mask_dark_threshold, Unit::kNone, {0, 1},
           "mask of each box: its dark pixels below this grey level (0: no masks)");
}

void DetectorOptions::Fields(FieldVisitor& v) {
  v.Enum("kind", &kind, {"classical", "oracle", "onnx"}, "2D detector");
  v.Section(
      "classical", [this](FieldVisitor& f) { classical.Fields(f); }, "threshold detector");
  v.Section(
      "oracle", [this](FieldVisitor& f) { oracle.Fields(f); }, "ground truth with errors");
  v.Section(
      "onnx", [this](FieldVisitor& f) { onnx.Fields(f); }, "learned SSD-style detector");
}

void SegmentationOptions::Fields(FieldVisitor& v) {
  v.Number("virtual_box_mm", &virtual_box_size, Unit::kMm, {1, 1000},
           "footprint of each hole's virtual box (paper: 60)");
  v.Number("virtual_box_margin_mm", &virtual_box_margin, Unit::kMm, {0, 100},
           "virtual box height above the highest possible part top");
  v.Flag("use_virtual_boxes", &use_virtual_boxes, "crop with the virtual boxes");
  v.Flag("use_detected_boxes", &use_detected_boxes, "crop with the detected boxes");
  v.Enum("crop", &crop, {"boxes", "mask"}, "box union, or the detector's masks");
  v.Enum("grouping", &grouping, {"volumes", "region_growing"},
         "points to parts by the holes' reachable volumes, or the paper's region growing");
  v.AutoNumber(
      "surface_clearance_mm", &surface_clearance, Unit::kMm, {0, 100},
      "points this close above the tray top are the tray (auto: 3 sigma of its height noise)");
  v.AutoNumber("grow_distance_mm", &grow_distance, Unit::kMm, {0.1, 100},
               "region growing distance (auto: from the noise and the pixel footprint)");
  v.Integer("grow_radius_px", &grow_radius_px, {1, 10}, "region growing neighbourhood");
  v.AutoInteger("min_found_points", &min_found_points, {1, 100000},
                "fewest points that make a part (auto: more than the tray's noise gives)");
  v.AutoInteger(
      "min_points", &min_points, {3, 100000},
      "fewest points of a part segment to fit (auto: 8, five unknowns and three to test)");
}

void CoarsePoseOptions::Fields(FieldVisitor& v) {
  v.AutoNumber("line_inlier_mm", &line_inlier, Unit::kMm, {0.1, 100},
               "axis RANSAC inlier distance (paper: 4; auto: 0.8 radius and 2 sigma of depth)");
  v.AutoNumber("plane_inlier_mm", &plane_inlier, Unit::kMm, {0.1, 100},
               "plane RANSAC inlier distance (paper: 2; auto: 0.4 radius and 2 sigma of depth)");
  v.Integer("ransac_iterations", &ransac_iterations, {1, 100000}, "RANSAC samples per fit");
  v.Enum("init", &init, {"paper", "pca", "multi_start"}, "ICP starting frame");
  v.Integer("starts", &starts, {1, 360}, "starting frames about the axis for multi_start");
  v.Flag("centre_origin", &centre_origin, "place the origin on the axis, not at the centroid");
  v.Flag("fit_cylinder", &fit_cylinder, "refine the axis with a cylinder fit to the side");
  v.Flag("tray_normal_start", &tray_normal_start, "also start ICP upright, keep the better fit");
}

void IcpOptions::Fields(FieldVisitor& v) {
  v.Enum("variant", &variant, {"point_to_point", "point_to_plane"}, "ICP error");
  v.Integer("max_iterations", &max_iterations, {1, 1000}, "stop rule 1 (paper: 20)");
  v.AutoNumber(
      "transformation_epsilon", &transformation_epsilon, Unit::kNone, {0, 1},
      "stop rule 2: rad + m of one step (paper: 1e-6 in mm; auto: 1/1000 pixel footprint)");
  v.AutoNumber("mse_change_mm2", &mse_change, Unit::kMm2, {0, 10000},
               "stop rule 3 (paper: 0.1; auto: 5 % of the depth noise's variance)");
  v.AutoNumber("max_correspondence_mm", &max_correspondence, Unit::kMm, {0.01, 100},
               "stop rule 4: correspondence distance (paper: 2; auto: 3 sigma of the noise)");
  v.Integer("model_points", &model_points, {10, 1000000}, "points of the model cloud");
  v.Flag("exact_surface", &exact_surface,
         "match a cylinder part against its exact surface, not its cloud");
  v.Flag("hole_prior", &hole_prior, "the part's bottom lies within its hole (point_to_plane)");
  v.Flag("sensor_weights", &sensor_weights, "weight residuals by the depth noise (point_to_plane)");
  v.Number("lateral_sigma_px", &lateral_sigma_px, Unit::kPixel, {0.01, 10}, "pixel position noise");
}

void RefineOptions::Fields(FieldVisitor& v) {
  v.Flag("silhouette", &silhouette, "refine with the detector's mask outline after ICP");
  v.Number("outline_sigma_px", &outline_sigma_px, Unit::kPixel, {0.05, 20}, "outline noise");
  v.Integer("iterations", &iterations, {1, 100}, "Gauss-Newton steps");
  v.Flag("upright_start", &upright_start,
         "refine from upright over the hole as well, the lower cost kept");
  v.Flag("outline_only", &outline_only,
         "pose a detected part with too few depth samples by its outline and the hole alone");
}

void GraspOptions::Fields(FieldVisitor& v) {
  v.Number("depth_below_top_mm", &depth_below_top, Unit::kMm, {0, 1000},
           "grasp point on the axis, below the top");
  v.AutoNumber("clearance_mm", &clearance, Unit::kMm, {0, 100},
               "room each jaw needs beyond the part (auto: 3 sigma of the pose along the closing)");
  v.Integer(
      "yaw_candidates", &yaw_candidates, {0, 360},
      "closing directions searched for the one clearest of the neighbours (0: the rule's alone)");
  v.Integer("height_candidates", &height_candidates, {1, 50},
            "grasp heights tried, deepest first, from depth_below_top up to min_depth_below_top "
            "(1: the first alone)");
  v.Number(
      "min_depth_below_top_mm", &min_depth_below_top, Unit::kMm, {0, 1000},
      "the highest grasp tried: its point on the axis, below the top (at most depth_below_top)");
}

void AcceptanceOptions::Fields(FieldVisitor& v) {
  v.AutoNumber("max_rmse_mm", &max_rmse, Unit::kMm, {0.01, 100},
               "largest RMS error of a trusted fit (auto: twice the noise's)");
  v.Number("min_inlier_fraction", &min_inlier_fraction, Unit::kNone, {0, 1},
           "smallest fraction of segment points matched");
  v.AutoNumber("max_bottom_offset_mm", &max_bottom_offset, Unit::kMm, {0.01, 1000},
               "largest distance of the fitted bottom outside the hole's floor (auto: 3 sigma)");
}

void SensorOptions::Fields(FieldVisitor& v) {
  v.AutoNumber("baseline_mm", &baseline, Unit::kMm, {1, 500},
               "stereo baseline (auto: the scene's camera.noise)");
  v.AutoNumber("subpixel_px", &subpixel_px, Unit::kPixel, {0, 2},
               "disparity noise (auto: the scene's camera; 0 under ideal depth)");
  v.AutoNumber("lateral_px", &lateral_px, Unit::kPixel, {0, 5},
               "lateral jitter of depth samples (auto: the scene's camera; 0 under ideal depth)");
  v.AutoNumber(
      "correlation_px", &correlation_px, Unit::kPixel, {1, 31},
      "window over which samples share their noise (auto: the scene's camera; 1: independent)");
  v.AutoNumber("window_px", &window_px, Unit::kPixel, {1, 31},
               "matching window each sample's depth is blended over, odd (auto: the scene's "
               "camera; 1: none)");
}

void TrayOptions::Fields(FieldVisitor& v) {
  v.Flag("localise", &localise, "find the tray in every frame and perceive relative to it");
  v.Enum("reference", &reference, {"tray", "camera"},
         "the calibration trusted for the world: the tray's (camera corrected) or the camera's");
  v.Section(
      "localisation", [this](FieldVisitor& f) { localisation.Fields(f); }, "finding the tray");
}

void PerceptionOptions::Fields(FieldVisitor& v) {
  v.Enum("thresholds", &thresholds, {"auto", "paper"},
         "what the auto thresholds take: derived from the cell, or the paper's fixed numbers");
  v.Section(
      "sensor", [this](FieldVisitor& f) { sensor.Fields(f); }, "the depth sensor's noise");
  v.Section(
      "tray", [this](FieldVisitor& f) { tray.Fields(f); }, "the tray's pose from the frame");
  v.Section(
      "detector", [this](FieldVisitor& f) { detector.Fields(f); }, "2D detection");
  v.Section(
      "segmentation", [this](FieldVisitor& f) { segmentation.Fields(f); }, "3D crop");
  v.Section(
      "coarse", [this](FieldVisitor& f) { coarse.Fields(f); }, "axis and plane fit");
  v.Section(
      "icp", [this](FieldVisitor& f) { icp.Fields(f); }, "model registration");
  v.Section(
      "refine", [this](FieldVisitor& f) { refine.Fields(f); }, "refinement by the outline");
  v.Section(
      "grasp", [this](FieldVisitor& f) { grasp.Fields(f); }, "grasp pose");
  v.Section(
      "acceptance", [this](FieldVisitor& f) { acceptance.Fields(f); }, "trusting a fit");
}

yaml::FieldError ClassicalDetectorOptions::Validate() const { return yaml::CheckFields(*this); }
yaml::FieldError OracleDetectorOptions::Validate() const { return yaml::CheckFields(*this); }
yaml::FieldError OnnxDetectorOptions::Validate() const { return yaml::CheckFields(*this); }
yaml::FieldError DetectorOptions::Validate() const { return yaml::CheckFields(*this); }
yaml::FieldError SegmentationOptions::Validate() const { return yaml::CheckFields(*this); }
yaml::FieldError CoarsePoseOptions::Validate() const { return yaml::CheckFields(*this); }
yaml::FieldError IcpOptions::Validate() const { return yaml::CheckFields(*this); }
yaml::FieldError RefineOptions::Validate() const { return yaml::CheckFields(*this); }
yaml::FieldError GraspOptions::Validate() const { return yaml::CheckFields(*this); }
yaml::FieldError AcceptanceOptions::Validate() const { return yaml::CheckFields(*this); }
yaml::FieldError SensorOptions::Validate() const { return yaml::CheckFields(*this); }

yaml::FieldError TrayOptions::Validate() const {
  if (yaml::FieldError e = yaml::CheckFields(*this)) return e;
  // the ranges are this field list's already
  if (yaml::FieldError e = localisation.CheckTogether()) return {"localisation." + e.key, e.why};
  return {};
}

yaml::FieldError PerceptionOptions::Validate() const {
  if (yaml::FieldError e = yaml::CheckFields(*this)) return e;
  if (const std::optional<double>& w = sensor.window_px;
      w && (*w != std::floor(*w) || static_cast<int>(*w) % 2 == 0)) {
    return {"sensor.window_px",
            yaml::FormatNumber(*w) +
                " has no centre pixel; allowed: odd whole numbers in [1, 31], or auto"};
  }
  if (yaml::FieldError e = tray.localisation.CheckTogether()) {
    return {"tray.localisation." + e.key, e.why};
  }
  return {};
}

}  // namespace traytwin::perception

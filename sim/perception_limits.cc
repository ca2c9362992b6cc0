#include "sim/perception_limits.h"

#include <algorithm>
#include <cmath>

#include "common/lean.h"
#include "common/units.h"
#include "common/yaml_fields.h"
#include "perception/cell_thresholds.h"
#include "perception/tray_localisation.h"
#include "sim/capture.h"
#include "sim/depth_sensor.h"
#include "sim/layout.h"

namespace traytwin::sim {
namespace {

std::string Mm(double metres) { return yaml::FormatNumber(std::round(metres * 1e4) / 10); }
std::string Mm2(double metres) { return yaml::FormatNumber(std::round(metres * 1e5) / 100); }
std::string Percent(double share) { return yaml::FormatNumber(std::round(share * 1000) / 10); }
std::string Deg(double radians) {
  return yaml::FormatNumber(std::round(radians * 1800 / kPi) / 10);
}

// The cell as perception's thresholds see it, from the scene alone (the calibration trusted).
perception::CellModel CellModelOf(const Scene& s, const PartDims& part, const Layout& layout) {
  perception::CellModel cell;
  cell.camera.intrinsics = CameraIntrinsicsOf(s.camera);
  cell.camera.depth_scale = s.camera.depth_unit;
  cell.camera.X_WC = CameraPose(s.camera, layout.X_WT);
  cell.tray = TrayPriorOf(s, layout);
  cell.part = {part.radius, part.length};
  cell.max_lean = MaxLean(0.5 * s.tray.hole_diameter, s.tray.hole_depth, part.radius);
  cell.noise = perception::ResolveSensor(PerceptionOptionsOf(s).sensor, perception::DepthNoise{},
                                         s.camera.depth_unit);
  const double area = 2 * kPi * part.radius * (part.length + part.radius);
  cell.model_spacing = std::sqrt(area / std::max(1, s.perception.icp.model_points));
  return cell;
}

std::string HoleName(const perception::TrayHole& h) {
  return "[" + std::to_string(h.hole[0]) + ", " + std::to_string(h.hole[1]) + "]";
}

// The key to blame for the sensor's noise: the perceived model where it is given, the
// camera's noise model where it differs from the D415's, else the camera (its distance,
// resolution or field of view).
std::string NoiseKey(const Scene& s) {
  const perception::SensorOptions& o = s.perception.sensor;
  if (o.baseline || o.subpixel_px || o.lateral_px) return "perception.sensor";
  const DepthNoiseConfig& n = s.camera.noise;
  const DepthNoiseConfig d415;
  return n.baseline != d415.baseline || n.subpixel_px != d415.subpixel_px ? "camera.noise"
                                                                          : "camera";
}

// A fit's residuals at a hole whose thresholds are `t`: a perfect fit must leave enough of
// its samples within max_correspondence, and an RMS under max_rmse.
std::optional<LimitViolation> CheckFitResiduals(const perception::PerceptionOptions& o,
                                                const perception::HoleThresholds& t,
                                                const std::string& where) {
  // a fit's residuals: a sample's noise along any surface normal has at least the smaller of
  // its standard deviations along and across the line of sight, so only erf(d / (sqrt 2 sigma))
  // of a perfect fit's samples lie within d of the surface, and those within max_correspondence
  // leave an RMS of sigma's Gaussian truncated there
  const double sigma_min = std::min(t.sigma_ray, t.sigma_lateral);
  const auto noise = [&] {
    return " (the smaller of the sensor's sigma along the line of sight, " + Mm2(t.sigma_ray) +
           " mm, and across it, " + Mm2(t.sigma_lateral) + " mm)";
  };
  const std::string preset = "perception.thresholds";
  const double within = perception::ShareWithinSigmas(t.max_correspondence / sigma_min);
  if (within < o.acceptance.min_inlier_fraction) {
    return LimitViolation{
        o.icp.max_correspondence ? "perception.icp.max_correspondence_mm" : preset,
        "within " + Mm2(t.max_correspondence) + " mm of the part's surface lie at most " +
            Percent(within) + " % of a perfect fit's samples" + where + noise() + ", under the " +
            Percent(o.acceptance.min_inlier_fraction) +
            " % perception.acceptance.min_inlier_fraction requires: no fit could be trusted"};
  }
  const double rms_floor = perception::TruncatedRms(sigma_min, t.max_correspondence);
  if (t.max_rmse < rms_floor) {
    return LimitViolation{
        o.acceptance.max_rmse ? "perception.acceptance.max_rmse_mm" : preset,
        Mm2(t.max_rmse) + " mm is below the " + Mm2(rms_floor) +
            " mm RMS the sensor's noise leaves on a perfect fit's correspondences within " +
            Mm2(t.max_correspondence) + " mm" + where + noise() +
            ": no fit could be trusted; allowed >= " + Mm2(rms_floor)};
  }
  return std::nullopt;
}

std::optional<LimitViolation> CheckHole(const Scene& s, const perception::PerceptionOptions& o,
                                        const perception::CellModel& cell, size_t h) {
  const perception::HoleThresholds t = perception::ResolveHoleThresholds(o, cell, h);
  const double stands_out = cell.part.length - cell.tray.hole_depth;
  const std::string where =
      " at hole " + HoleName(cell.tray.holes[h]) + " (" + Mm(t.depth) + " mm from the camera)";
  if (stands_out <= t.surface_clearance) {
    std::string key = NoiseKey(s);
    std::string why =
        "3 sigma of the sensor's height noise " + Mm(t.sigma_height) + " mm, or two depth units";
    if (o.segmentation.surface_clearance) {
      key = "perception.segmentation.surface_clearance_mm";
      why = "as given";
    } else if (2 * s.camera.depth_unit >= 3 * t.sigma_height) {
      key = "camera.depth_unit_mm";
    }
    return LimitViolation{
        key, "the parts stand " + Mm(stands_out) + " mm out of the tray, within the " +
                 Mm(t.surface_clearance) + " mm surface clearance perception keeps off it" + where +
                 " (" + why + "): no part could be told from the tray; bring the camera closer" +
                 " or use a sensor with less noise"};
  }
  // below one sigma of the tray's height noise, over 16 % of the tray's own samples pass the
  // clearance (half of them at 0) and empty holes look occupied
  if (o.segmentation.surface_clearance && *o.segmentation.surface_clearance < t.sigma_height) {
    return LimitViolation{
        "perception.segmentation.surface_clearance_mm",
        Mm(*o.segmentation.surface_clearance) +
            " mm is below one sigma of the tray's height noise" + where + ", " +
            Mm(t.sigma_height) +
            " mm: over 16 % of the tray's own samples would pass it and empty holes look occupied; "
            "allowed >= " +
            Mm(t.sigma_height)};
  }
  const int needed = std::max(t.min_points, t.min_found_points);
  if (t.expected_points < needed) {
    std::string key = "camera";
    std::string what = "perception needs " + std::to_string(needed) + " to find and fit one";
    if (o.segmentation.min_points && t.min_points >= needed) {
      key = "perception.segmentation.min_points";
    } else if (o.segmentation.min_found_points && t.min_found_points >= needed) {
      key = "perception.segmentation.min_found_points";
    } else {
      what += " (one pixel spans " + Mm(t.footprint) + " mm there)";
    }
    return LimitViolation{
        key, "a part shows at most " + yaml::FormatNumber(std::round(t.expected_points * 10) / 10) +
                 " depth pixels above the tray's clearance" + where + "; " + what +
                 "; bring the camera closer, narrow its field of view or raise its resolution"};
  }
  if (std::optional<LimitViolation> v = CheckFitResiduals(o, t, where)) return v;
  // a band around the top face as deep as the parts stand out takes their tops for the tray
  const perception::TrayLocalisationOptions& loc = o.tray.localisation;
  if (o.tray.localise && loc.inlier_sigmas * t.sigma_height >= stands_out) {
    return LimitViolation{
        "perception.tray.localisation.inlier_sigmas",
        yaml::FormatNumber(loc.inlier_sigmas) + " sigma of the height noise is " +
            Mm(loc.inlier_sigmas * t.sigma_height) + " mm" + where +
            ": the top face's band would take in the parts, which stand " + Mm(stands_out) +
            " mm out of it; allowed < " +
            yaml::FormatNumber(std::floor(stands_out / t.sigma_height * 10) / 10)};
  }
  return std::nullopt;
}

// The tray's localisation must find its top face in what the camera gives with the sensor
// perception believes in: (1) the plane is found among the points within inlier_sigmas of the
// believed depth noise, which under the camera's own Gaussian noise holds
// erf(inlier_sigmas sigma_believed / (sqrt 2 sigma_camera)) of the face's points; (2) the precise
// fit takes the face's points clear of every rim and the outline by inlier_sigmas of the believed
// lateral noise. Each share must reach min_plane_fraction (the dropout takes more of both).
std::optional<LimitViolation> CheckSensorBelief(const Scene& s,
                                                const perception::PerceptionOptions& o,
                                                const perception::CellModel& cell) {
  if (!o.tray.localise) return std::nullopt;
  const perception::TrayLocalisationOptions& loc = o.tray.localisation;
  const perception::DepthNoise camera = PerceivedDepthNoise(s.camera);
  const double z = (cell.camera.X_WC.inverse() * cell.tray.X_WT.translation()).z();
  const double fx = cell.camera.intrinsics.fx;
  const std::string where = " at the tray's centre (" + Mm(z) + " mm from the camera)";
  const std::string needed =
      "under the " + Percent(loc.min_plane_fraction) +
      " % of them perception.tray.localisation.min_plane_fraction requires: the tray "
      "could not be found";
  const double believed = cell.noise.AxialSigma(z, fx), actual = camera.AxialSigma(z, fx);
  const double band_share = perception::ShareWithinSigmas(loc.inlier_sigmas * believed / actual);
  if (band_share < loc.min_plane_fraction) {
    const perception::SensorOptions& so = s.perception.sensor;
    const std::string key = so.subpixel_px ? "perception.sensor.subpixel_px"
                            : so.baseline  ? "perception.sensor.baseline_mm"
                                           : "perception.sensor";
    return LimitViolation{
        key, "perception takes the depth noise" + where + " for " + Mm2(believed) +
                 " mm (sigma), the camera's is " + Mm2(actual) + " mm: the top face's band of " +
                 yaml::FormatNumber(loc.inlier_sigmas) + " sigma holds " + Percent(band_share) +
                 " % of its points, " + needed +
                 "; give perception.sensor the camera's noise (unset, it is the D415's)"};
  }
  const double reach = loc.inlier_sigmas * cell.noise.LateralSigma(z, fx);
  const double clear_share = perception::TopFaceShareClear(cell.tray, reach);
  if (clear_share < loc.min_plane_fraction) {
    const std::string key = s.perception.sensor.lateral_px ? "perception.sensor.lateral_px"
                            : s.camera.noise.lateral_px != DepthNoiseConfig().lateral_px
                                ? "camera.noise.lateral_px"
                                : "camera";
    return LimitViolation{
        key, "perception places a depth sample to within " + Mm(reach) + " mm" + where + " (" +
                 yaml::FormatNumber(loc.inlier_sigmas) +
                 " sigma of its lateral noise): " + Percent(clear_share) +
                 " % of the top face lies that far clear of the holes and the outline, " + needed};
  }
  return std::nullopt;
}

}  // namespace

std::optional<LimitViolation> CheckPerceptionLimits(const Scene& s, const PartDims& part) {
  const perception::PerceptionOptions o = PerceptionOptionsOf(s);
  const double stands_out = part.length - s.tray.hole_depth;

  // the localisation searches only as far as it is told the calibration may be off
  const perception::TrayLocalisationOptions& loc = o.tray.localisation;
  const CalibrationConfig& c = s.calibration;
  if (o.tray.localise) {
    const double moved = std::max(c.camera_position_error, c.tray_position_error);
    const double turned = std::max(c.camera_rotation_error, c.tray_rotation_error);
    const std::string which = c.camera_position_error >= c.tray_position_error ? "camera" : "tray";
    if (moved > loc.max_position_error) {
      return LimitViolation{
          "calibration." + which + "_position_error_mm",
          Mm(moved) + " mm is beyond the " + Mm(loc.max_position_error) +
              " mm the tray localisation searches (perception.tray.localisation." +
              "max_position_error_mm); allowed [0, " + Mm(loc.max_position_error) + "]"};
    }
    if (turned > loc.max_rotation_error) {
      const std::string turned_which =
          c.camera_rotation_error >= c.tray_rotation_error ? "camera" : "tray";
      return LimitViolation{
          "calibration." + turned_which + "_rotation_error_deg",
          Deg(turned) + " deg is beyond the " + Deg(loc.max_rotation_error) +
              " deg the tray localisation searches (perception.tray.localisation." +
              "max_rotation_error_deg); allowed [0, " + Deg(loc.max_rotation_error) + "]"};
    }
  }

  // the grasp must lie on the part's standing length and leave each jaw its room
  if (o.grasp.depth_below_top > stands_out) {
    return LimitViolation{
        "perception.grasp.depth_below_top_mm",
        Mm(o.grasp.depth_below_top) + " mm puts the grasp below the tray's top: the parts stand " +
            Mm(stands_out) + " mm out of it; allowed [0, " + Mm(stands_out) + "]"};
  }
  if (o.grasp.min_depth_below_top > o.grasp.depth_below_top) {
    return LimitViolation{"perception.grasp.min_depth_below_top_mm",
                          Mm(o.grasp.min_depth_below_top) +
                              " mm is deeper than the deepest grasp tried, depth_below_top_mm " +
                              Mm(o.grasp.depth_below_top) + "; allowed [0, " +
                              Mm(o.grasp.depth_below_top) + "]"};
  }
  const double room = 0.5 * (s.gripper.opening - 2 * part.radius);
  if (o.grasp.clearance && *o.grasp.clearance > room) {
    return LimitViolation{"perception.grasp.clearance_mm",
                          Mm(*o.grasp.clearance) + " mm of room for each jaw does not fit: the " +
                              Mm(s.gripper.opening) + " mm opening leaves " + Mm(room) +
                              " mm each side of a " + Mm(2 * part.radius) +
                              " mm part; allowed [0, " + Mm(room) + "]"};
  }

  const Layout layout = BuildLayout(s, part);
  const perception::CellModel cell = CellModelOf(s, part, layout);
  for (size_t h = 0; h < cell.tray.holes.size(); ++h) {
    if (std::optional<LimitViolation> v = CheckHole(s, o, cell, h)) return v;
  }
  return CheckSensorBelief(s, o, cell);
}

}  // namespace traytwin::sim

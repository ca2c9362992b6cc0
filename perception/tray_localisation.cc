#include "perception/tray_localisation.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <tuple>

#include "common/errors.h"
#include "perception/tray_localisation_internal.h"

namespace traytwin::perception {
namespace tray_internal {

TrayShape::TrayShape(const TrayPrior& prior)
    : rows(prior.rows),
      cols(prior.cols),
      pitch(prior.pitch),
      radius(0.5 * prior.hole_diameter),
      margin(prior.margin),
      depth(prior.hole_depth),
      outline_known(prior.thickness > 0),
      half(0.5 * prior.cols * prior.pitch + prior.margin,
           0.5 * prior.rows * prior.pitch + prior.margin) {}

Eigen::Vector2d TrayShape::HoleCentre(int row, int col) const {
  return {(col - 0.5 * (cols - 1)) * pitch, (0.5 * (rows - 1) - row) * pitch};
}

Eigen::Vector2d TrayShape::NearestHole(double x, double y) const {
  const int col = std::clamp(static_cast<int>(std::floor(x / pitch + 0.5 * cols)), 0, cols - 1);
  const int row = std::clamp(static_cast<int>(std::floor(0.5 * rows - y / pitch)), 0, rows - 1);
  return HoleCentre(row, col);
}

double TrayShape::HoleDistance(double x, double y) const {
  return (Eigen::Vector2d(x, y) - NearestHole(x, y)).norm();
}

bool TrayShape::OnTopFace(double x, double y, double band) const {
  if (std::abs(x) > half.x() - band || std::abs(y) > half.y() - band) return false;
  const double clear = radius + band;
  return (Eigen::Vector2d(x, y) - NearestHole(x, y)).squaredNorm() > clear * clear;
}

bool TrayShape::SeesFace(const Eigen::Vector2d& q, const Eigen::Vector2d& back, double band) const {
  if (std::abs(q.x()) > half.x() - band || std::abs(q.y()) > half.y() - band) return false;
  const double clear2 = (radius + band) * (radius + band);
  const Eigen::Vector2d near = NearestHole(q.x(), q.y());
  if ((q - near).squaredNorm() <= clear2) return false;
  const Eigen::Vector2d far = q + back;
  if (std::abs(far.x()) > half.x() || std::abs(far.y()) > half.y()) return true;
  // the holes of the cells of both ends
  const double length2 = back.squaredNorm();
  for (const Eigen::Vector2d& c : {near, NearestHole(far.x(), far.y())}) {
    const double t = length2 > 0 ? std::clamp((c - q).dot(back) / length2, 0.0, 1.0) : 0.0;
    if ((q + t * back - c).squaredNorm() <= clear2) return false;
  }
  return true;
}

GreyImage MakeGreyImage(const cv::Mat& rgb, cv::Rect roi) {
  GreyImage image;
  roi &= cv::Rect(0, 0, rgb.cols, rgb.rows);
  image.origin = roi.tl();
  if (roi.area() <= 0) return image;
  cv::Mat grey;
  cv::cvtColor(rgb(roi), grey, cv::COLOR_RGB2GRAY);
  grey.convertTo(image.grey, CV_32F);
  return image;
}

}  // namespace tray_internal

namespace {

using namespace tray_internal;

double Milliseconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - since)
      .count();
}

// Share of the top face (outside the holes) that projects into the image at X_CT.
double VisibleFraction(const TrayShape& shape, const Eigen::Isometry3d& X_CT,
                       const CameraIntrinsics& k) {
  constexpr int kGrid = 48;
  int face = 0, seen = 0;
  for (int j = 0; j < kGrid; ++j) {
    for (int i = 0; i < kGrid; ++i) {
      const double x = shape.half.x() * (2 * (i + 0.5) / kGrid - 1);
      const double y = shape.half.y() * (2 * (j + 0.5) / kGrid - 1);
      if (!shape.OnTopFace(x, y, 0)) continue;
      ++face;
      const Eigen::Vector3d p = X_CT * Eigen::Vector3d(x, y, 0);
      seen += p.z() > 0 && k.Contains(k.Project(p));
    }
  }
  return face > 0 ? double(seen) / face : 0.0;
}

// Image box of the top face's outline widened by `widen`, clipped to the image.
cv::Rect ImageBox(const TrayShape& shape, const Eigen::Isometry3d& X_CT, const CameraIntrinsics& k,
                  double widen) {
  double u0 = 1e9, v0 = 1e9, u1 = -1e9, v1 = -1e9;
  for (double sx : {-1.0, 1.0}) {
    for (double sy : {-1.0, 1.0}) {
      const Eigen::Vector3d p =
          X_CT * Eigen::Vector3d(sx * (shape.half.x() + widen), sy * (shape.half.y() + widen), 0);
      // a corner behind the camera: the box is the whole image
      if (p.z() <= 1e-3) return cv::Rect(0, 0, k.width, k.height);
      const Eigen::Vector2d px = k.Project(p);
      u0 = std::min(u0, px.x()), v0 = std::min(v0, px.y());
      u1 = std::max(u1, px.x()), v1 = std::max(v1, px.y());
    }
  }
  u0 = std::clamp(u0, 0.0, double(k.width)), u1 = std::clamp(u1, 0.0, double(k.width));
  v0 = std::clamp(v0, 0.0, double(k.height)), v1 = std::clamp(v1, 0.0, double(k.height));
  return cv::Rect(cv::Point(int(u0), int(v0)), cv::Point(int(std::ceil(u1)), int(std::ceil(v1))));
}

int StrideFor(const cv::Rect& roi, int max_points) {
  return std::max(1, static_cast<int>(std::ceil(std::sqrt(double(roi.area()) / max_points))));
}

// Pixels of the stride grid over `roi` whose line of sight meets the top face at X_CT: the
// depth points the face would give with no dropout and nothing in front of it.
int ExpectedFacePoints(const TrayShape& shape, const Eigen::Isometry3d& X_CT,
                       const CameraIntrinsics& k, const cv::Rect& roi, int stride) {
  const Eigen::Isometry3d X_TC = X_CT.inverse();
  const Eigen::Vector3d origin_T = X_TC.translation();
  int n = 0;
  for (int v = roi.y; v < roi.y + roi.height; v += stride) {
    for (int u = roi.x; u < roi.x + roi.width; u += stride) {
      const Eigen::Vector3d ray_T = X_TC.linear() * k.BackProject(u, v, 1.0);
      if (ray_T.z() >= 0) continue;
      const Eigen::Vector3d p = origin_T - (origin_T.z() / ray_T.z()) * ray_T;
      n += shape.OnTopFace(p.x(), p.y(), 0);
    }
  }
  return n;
}

// Grey level of the top face and the tolerance that tells it from other surfaces: the median
// and robust spread over the pixels of depth points on the face.
void MeasureTopGrey(const std::vector<DepthPoint>& points, const TrayShape& shape,
                    const Eigen::Isometry3d& X_CT, double band, double grey_sigmas,
                    GreyImage* image) {
  const Eigen::Isometry3f X_TC = X_CT.inverse().cast<float>();
  std::vector<double> grey;
  for (const DepthPoint& p : points) {
    const Eigen::Vector3f q = X_TC * p.p_C;
    if (!shape.OnTopFace(q.x(), q.y(), band)) continue;
    const float g = image->Pixel(p.u, p.v);
    if (g >= 0) grey.push_back(g);
  }
  image->top_level = Median(&grey);
  for (double& g : grey) g = std::abs(g - image->top_level);
  image->top_tolerance = std::max(1.0, grey_sigmas * 1.4826 * Median(&grey));
}

}  // namespace

void TrayLocalisationOptions::Fields(yaml::FieldVisitor& v) {
  using yaml::Unit;
  v.Number("max_position_error_mm", &max_position_error, Unit::kMm, {0, 1000},
           "how far each given pose (camera, tray) may be moved off the truth");
  v.Number("max_rotation_error_deg", &max_rotation_error, Unit::kDeg, {0, 28},
           "how far each given pose may be turned off the truth (under 0.5 rad: the search's "
           "small-angle bounds)");
  v.Number("inlier_sigmas", &inlier_sigmas, Unit::kNone, {0.5, 20},
           "top-face points lie within this many sensor sigmas of it");
  v.Number("tukey_constant", &tukey_constant, Unit::kNone, {1, 20},
           "Tukey's biweight cut, in robust sigmas");
  v.Number("ransac_confidence", &ransac_confidence, Unit::kNone, {0.5, 0.999999},
           "probability that RANSAC draws a sample of top-face points");
  v.Integer("max_points", &max_points, {100, 10000000}, "most depth points used");
  v.Number("edge_spacing_px", &edge_spacing_px, Unit::kPixel, {0.5, 100},
           "spacing of edge samples along rims and outline");
  v.Integer("max_edge_samples", &max_edge_samples, {10, 1000000},
            "most rim and outline samples; beyond, spaced wider");
  v.Number("grey_sigmas", &grey_sigmas, Unit::kNone, {1, 50},
           "top-face pixels lie within this many robust sigmas of its grey level");
  v.Integer("iterations", &iterations, {2, 100},
            "rounds of edge search and Gauss-Newton at most (one on a quarter of the points, then "
            "one on all)");
  v.Number("step_tolerance_px", &step_tolerance_px, Unit::kPixel, {0, 100},
           "a step moving the tray less than this ends the fit");
  v.Number("min_visible_fraction", &min_visible_fraction, Unit::kNone, {0, 1},
           "share of the top face that must lie in the image");
  v.Number("min_plane_fraction", &min_plane_fraction, Unit::kNone, {0, 1},
           "share of the top face's expected depth points that must be found on it");
  v.Number("min_edge_fraction", &min_edge_fraction, Unit::kNone, {0, 1},
           "share of the rim and outline samples that must find their edge");
  v.Number("min_outline_contrast", &min_outline_contrast, Unit::kNone, {0, 1},
           "lead of the outline's best place over one a pitch away, in shares of a shift's cost");
}

double TopFaceShareClear(const TrayPrior& tray, double reach) {
  const TrayShape shape(tray);
  // samples a 64th of the pitch apart (and no more than 1024 along the longer side: a wide
  // border or a fine pitch), the count at `reach` over that at 0, on a regular grid over the face
  const double step = std::max(shape.pitch / 64, 2 * shape.half.maxCoeff() / 1024);
  int64_t face = 0, clear = 0;
  for (double y = -shape.half.y() + 0.5 * step; y < shape.half.y(); y += step) {
    for (double x = -shape.half.x() + 0.5 * step; x < shape.half.x(); x += step) {
      if (!shape.OnTopFace(x, y, 0)) continue;
      ++face;
      clear += shape.OnTopFace(x, y, reach);
    }
  }
  return face > 0 ? static_cast<double>(clear) / face : 0.0;
}

yaml::FieldError TrayLocalisationOptions::Validate() const {
  if (yaml::FieldError e = yaml::CheckFields(*this)) return e;
  return CheckTogether();
}

yaml::FieldError TrayLocalisationOptions::CheckTogether() const {
  // under Gaussian noise the top face's band of inlier_sigmas holds erf(inlier_sigmas / sqrt 2)
  // of its points at most (the dropout and what the parts hide take more)
  const double band_share = ShareWithinSigmas(inlier_sigmas);
  if (min_plane_fraction >= band_share) {
    return {"min_plane_fraction", yaml::FormatNumber(min_plane_fraction) +
                                      " must be below erf(inlier_sigmas / sqrt 2), the share of "
                                      "the top face's points its band holds "
                                      "under Gaussian noise" +
                                      Format(", %.4f; allowed [0, %.4f)", band_share, band_share)};
  }
  return {};
}

namespace {

// How far any point of the tray may be from where the given poses put it ...
double MaxOffset(const TrayShape& shape, const Eigen::Isometry3d& X_CT_given,
                 const DepthNoise& noise, double fx, const TrayLocalisationOptions& o) {
  const double distance = X_CT_given.translation().norm();
  // ... and never less than a sample's own noise, inlier_sigmas of the sensor's at the tray
  // across and along the line of sight, so that a calibration trusted exactly still finds its
  // tray (the tilt's noise is allowed for where planes are fitted)
  const double z = std::max(X_CT_given.translation().z(), 1e-3);
  return std::max(
      2 * o.max_position_error + o.max_rotation_error * (distance + 2 * shape.HalfDiagonal()),
      o.inlier_sigmas * std::hypot(noise.AxialSigma(z, fx), noise.LateralSigma(z, fx)));
}

// Step 1 of LocaliseTray: the top face's plane, from the depth points where the given tray's
// face lies, and the given pose turned and moved the least that puts its top face on it; a
// reason instead where too few points lie on a plane or the plane lies too far.
struct TopFaceStep {
  std::string reason;
  std::vector<DepthPoint>
      points;  ///< a quarter of the points around the tray, for the coarse steps
  Eigen::Isometry3d X_CT_plane = Eigen::Isometry3d::Identity();
};

TopFaceStep FindTopFace(const Frame& frame, const DepthNoise& noise, const TrayShape& shape,
                        const Eigen::Isometry3d& X_CT_given, double max_offset, double max_turn,
                        const TrayLocalisationOptions& o) {
  const CameraIntrinsics& k = frame.camera.intrinsics;
  TopFaceStep step;
  const cv::Rect around = ImageBox(shape, X_CT_given, k, max_offset + shape.pitch);
  // a quarter of the points for the coarse steps: the final fit takes them all
  const int stride = StrideFor(around, o.max_points / 4);
  step.points = CollectPoints(frame, noise, around, stride);
  const std::vector<DepthPoint>& points = step.points;
  const int expected = ExpectedFacePoints(shape, X_CT_given, k, around, stride);
  std::vector<DepthPoint> on_given;
  const Eigen::Isometry3f X_TC_given = X_CT_given.inverse().cast<float>();
  for (const DepthPoint& p : points) {
    const Eigen::Vector3f q = X_TC_given * p.p_C;
    if (std::abs(q.x()) <= shape.half.x() && std::abs(q.y()) <= shape.half.y())
      on_given.push_back(p);
  }
  const double face_area =
      4 * shape.half.prod() - shape.rows * shape.cols * M_PI * shape.radius * shape.radius;
  const double share = 0.5 * face_area / (4 * shape.half.prod());
  const Eigen::Vector3d normal_given = X_CT_given.linear().col(2);
  const TopPlane plane = FitTopPlane(on_given, normal_given, max_turn, share, o);
  const int needed = std::max(3, static_cast<int>(std::ceil(o.min_plane_fraction * expected)));
  if (!plane.ok || plane.inliers < needed) {
    step.reason = Format(
        "only %.0f depth points lie on a plane near the calibrated tray top "
        "(at least %.0f needed)",
        plane.ok ? plane.inliers : 0, needed);
    return step;
  }
  const double lift = plane.normal.dot(X_CT_given.translation()) - plane.offset;
  if (std::abs(lift) > max_offset) {
    step.reason = Format(
        "the top face found lies %.1f mm from the calibrated one (at most %.1f mm "
        "expected)",
        1e3 * std::abs(lift), 1e3 * max_offset);
    return step;
  }
  // the given pose turned and moved the least that puts its top face on the plane
  Eigen::Isometry3d& X_CT_plane = step.X_CT_plane;
  X_CT_plane = X_CT_given;
  X_CT_plane.linear() =
      Eigen::Quaterniond::FromTwoVectors(normal_given, plane.normal).toRotationMatrix() *
      X_CT_given.linear();
  X_CT_plane.translation() -= lift * plane.normal;
  return step;
}

// The tray found: the precise fit's pose `X_WT` and what it measured.
void TakeFit(const PoseFit& fit, const Eigen::Isometry3d& X_WT, const TrayPrior& given,
             TrayLocalisation* out) {
  out->ok = true;
  out->X_WT = X_WT;
  out->covariance = fit.covariance;
  std::tie(out->position_sigma, out->rotation_sigma) = PoseSigmas(fit.covariance);
  out->correction_translation = X_WT.translation() - given.X_WT.translation();
  out->correction_angle =
      Eigen::AngleAxisd(given.X_WT.linear().transpose() * X_WT.linear()).angle();
  out->plane_points = fit.plane_points;
  out->plane_rms = fit.plane_rms;
  out->rim_points = fit.rim_points;
  out->outline_points = fit.outline_points;
  out->edge_rms_px = fit.edge_rms_px;
}

}  // namespace

TrayLocalisation LocaliseTray(const Frame& frame, const TrayPrior& given, const DepthNoise& noise,
                              const TrayLocalisationOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  const CameraIntrinsics& k = frame.camera.intrinsics;
  yaml::ThrowIfInvalid(o.Validate(), "TrayLocalisationOptions");
  TT_DEMAND(frame.rgb.type() == CV_8UC3 && frame.depth.type() == CV_16UC1);
  TT_DEMAND(frame.rgb.cols == k.width && frame.rgb.rows == k.height);
  TT_DEMAND(frame.depth.size() == frame.rgb.size());
  TT_DEMAND(given.rows > 0 && given.cols > 0 && given.pitch > given.hole_diameter &&
            given.hole_diameter > 0);
  TrayLocalisation out;
  out.X_WT = given.X_WT;
  auto refuse = [&](std::string reason) {
    out.reason = std::move(reason);
    out.milliseconds = Milliseconds(start);
    return out;
  };
  const TrayShape shape(given);
  const Eigen::Isometry3d X_CT_given = frame.camera.X_WC.inverse() * given.X_WT;

  const double visible = VisibleFraction(shape, X_CT_given, k);
  if (visible < o.min_visible_fraction) {
    return refuse(
        Format("only %.0f %% of the calibrated tray's top face lies in the image "
               "(at least %.0f %% needed)",
               100 * visible, 100 * o.min_visible_fraction));
  }
  const double max_offset = MaxOffset(shape, X_CT_given, noise, k.fx, o);
  const double max_turn = 2 * o.max_rotation_error;

  // 1. the top face's plane, from the points where the given tray's face lies
  const TopFaceStep top = FindTopFace(frame, noise, shape, X_CT_given, max_offset, max_turn, o);
  if (!top.reason.empty()) return refuse(top.reason);
  const std::vector<DepthPoint>& points = top.points;
  const Eigen::Isometry3d& X_CT_plane = top.X_CT_plane;

  // 2. the grid's place in the plane
  // the folded points' bins: a pixel's footprint, but no finer than a 24th of the pitch (a
  // millimetre for the default tray): what stands in the holes moves the grid's place by more
  const double bin =
      std::max(DepthNoise::Footprint(X_CT_plane.translation().z(), k.fx), shape.pitch / 24);
  const GridPlacement grid = PlaceGrid(points, X_CT_plane, shape, max_offset, max_turn, bin, o);
  if (!grid.ok) return refuse(grid.reason);

  // 3. the precise fit, over the points and pixels of the tray found
  const cv::Rect box = ImageBox(shape, grid.X_CT, k, grid.uncertainty + shape.pitch / 2);
  const std::vector<DepthPoint> face_points =
      CollectPoints(frame, noise, box, StrideFor(box, o.max_points));
  GreyImage image = MakeGreyImage(frame.rgb, box);
  MeasureTopGrey(
      face_points, shape, grid.X_CT,
      grid.uncertainty + o.inlier_sigmas * noise.LateralSigma(X_CT_plane.translation().z(), k.fx),
      o.grey_sigmas, &image);
  const int box_stride = StrideFor(box, o.max_points);
  const PoseFit fit =
      FitTrayPose({frame, noise, shape, image, face_points, o}, grid.X_CT, grid.uncertainty);
  if (!fit.ok) return refuse(fit.reason);
  const int face_needed = std::max(
      3, static_cast<int>(std::ceil(o.min_plane_fraction *
                                    ExpectedFacePoints(shape, fit.X_CT, k, box, box_stride))));
  if (fit.plane_points < face_needed) {
    return refuse(Format("only %.0f depth points lie on the top face found (at least %.0f needed)",
                         fit.plane_points, face_needed));
  }
  const double visible_found = VisibleFraction(shape, fit.X_CT, k);
  if (visible_found < o.min_visible_fraction) {
    return refuse(
        Format("only %.0f %% of the tray's top face lies in the image (at least %.0f %% "
               "needed)",
               100 * visible_found, 100 * o.min_visible_fraction));
  }

  const Eigen::Isometry3d X_WT = frame.camera.X_WC * fit.X_CT;
  if (!X_WT.matrix().allFinite() || !fit.covariance.allFinite()) {
    return refuse("the fit did not converge to a finite pose");
  }
  TakeFit(fit, X_WT, given, &out);
  out.milliseconds = Milliseconds(start);
  return out;
}

TrayPrior RelocatedTray(const TrayPrior& given, const TrayLocalisation& found) {
  TrayPrior moved = given;
  if (!found.ok) return moved;
  const Eigen::Isometry3d change = found.X_WT * given.X_WT.inverse();
  moved.X_WT = found.X_WT;
  for (TrayHole& h : moved.holes) h.p_W = change * h.p_W;
  return moved;
}

}  // namespace traytwin::perception

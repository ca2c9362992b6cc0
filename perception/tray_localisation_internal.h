#pragma once
// The stages of LocaliseTray (tray_localisation.h), shared by its .cc files. Everything here
// is in the camera frame C: the depth points are where the camera saw them whatever its given
// pose, and the tray is sought as X_CT.

#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <string>
#include <utility>
#include <vector>

#include "perception/tray_localisation.h"

namespace traytwin::perception::tray_internal {

// The tray's top face in its own frame T: z = 0, z up, rows along -y, columns along +x.
struct TrayShape {
  explicit TrayShape(const TrayPrior& prior);
  int rows = 0, cols = 0;
  double pitch = 0, radius = 0, margin = 0, depth = 0;
  // The prior gives the outline (a tray.json with `margin` and `thickness`); without it the
  // grid is placed within half a pitch of its given pose and no outline edge is used.
  bool outline_known = true;
  Eigen::Vector2d half = Eigen::Vector2d::Zero();  // top face's half extents
  Eigen::Vector2d HoleCentre(int row, int col) const;
  // Centre of the hole whose cell holds (x, y), or of the nearest cell.
  Eigen::Vector2d NearestHole(double x, double y) const;
  // Distance from (x, y) to the centre of the hole whose cell holds it (or the nearest cell).
  double HoleDistance(double x, double y) const;
  // Inside the outline by `band` and outside every hole's circle by `band`.
  bool OnTopFace(double x, double y, double band) const;
  // OnTopFace for the segment from `q` to `q + back` (shorter than a pitch): no hole's circle
  // widened by `band` meets it.
  bool SeesFace(const Eigen::Vector2d& q, const Eigen::Vector2d& back, double band) const;
  double HalfDiagonal() const { return half.norm(); }
};

// A depth pixel back-projected, with its noise along the line of sight.
struct DepthPoint {
  Eigen::Vector3f p_C;
  float sigma_z;  // planar depth standard deviation
  int u, v;
};

// Every `stride`-th pixel of `roi` (clipped to the image) that has depth.
std::vector<DepthPoint> CollectPoints(const Frame& frame, const DepthNoise& noise, cv::Rect roi,
                                      int stride);

// Standard deviation of a point's distance from a plane of normal `n` (camera frame): its depth
// error moves it along its line of sight.
inline double NormalSigma(const DepthPoint& p, const Eigen::Vector3d& n) {
  const Eigen::Vector3d ray = p.p_C.cast<double>() / p.p_C.z();
  return p.sigma_z * std::max(std::abs(n.dot(ray)), 0.05);
}

struct TopPlane {
  bool ok = false;
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // unit, toward the camera
  double offset = 0;                                  // normal . p = offset on the plane
  int inliers = 0;
};

// RANSAC of three-point planes within `max_tilt` of `normal_guess` over `points` (`share`: the
// lowest expected fraction of them on the plane), then weighted least squares of the inliers.
TopPlane FitTopPlane(const std::vector<DepthPoint>& points, const Eigen::Vector3d& normal_guess,
                     double max_tilt, double share, const TrayLocalisationOptions& options);

// Coarse in-plane placement of the hole grid and outline.
struct GridPlacement {
  bool ok = false;
  std::string reason;
  Eigen::Isometry3d X_CT = Eigen::Isometry3d::Identity();
  double uncertainty = 0;  // bound on any top-face point's in-plane error, metres
};

// `X_CT` has its top face on the measured plane; its in-plane position may be off by up to
// `max_offset` and its yaw by `max_yaw`. `points` are all depth points around the tray; `bin`
// the histogram's cell (about a pixel's footprint).
GridPlacement PlaceGrid(const std::vector<DepthPoint>& points, const Eigen::Isometry3d& X_CT,
                        const TrayShape& shape, double max_offset, double max_yaw, double bin,
                        const TrayLocalisationOptions& options);

// The colour image's grey levels over a region, and the top face's grey level.
struct GreyImage {
  cv::Mat grey;      // CV_32F, 0-255
  cv::Point origin;  // of `grey` in the frame
  double top_level = 0, top_tolerance = 0;
  // Grey of frame pixel (u, v); -1 outside.
  float Pixel(int u, int v) const {
    const int x = u - origin.x, y = v - origin.y;
    return x >= 0 && y >= 0 && x < grey.cols && y < grey.rows ? grey.at<float>(y, x) : -1.0f;
  }
};

GreyImage MakeGreyImage(const cv::Mat& rgb, cv::Rect roi);

// What the precise fit is given.
struct FitInputs {
  const Frame& frame;
  const DepthNoise& noise;
  const TrayShape& shape;
  const GreyImage& image;
  const std::vector<DepthPoint>& points;
  const TrayLocalisationOptions& options;
};

// The kinds of sample the fit weighs: rim edges in the colour or the depth image, outline edges
// (colour), depth points on the face.
enum Kind { kRimColour, kRimDepth, kOutline, kFace, kNone };

// Each side of an edge must hold for this far along its normal, pixels.
constexpr double kEdgeSidePx = 1.5;

// A point of the top face's edge and the in-plane direction toward the face.
struct EdgeModel {
  Eigen::Vector3d p_T;
  Eigen::Vector3d toward_top_T;
  Kind kind;
  double back, ahead;  // search extents off and onto the face, metres in the plane
  double weight;       // share of an independent sample (see the outline's sides)
};

// The samples of the rims and the outline, about `edge_spacing_px` apart in the image at X_CT,
// each in the image that shows it.
std::vector<EdgeModel> EdgeModels(const TrayShape& shape, const Eigen::Isometry3d& X_CT,
                                  const CameraIntrinsics& k, const DepthNoise& noise,
                                  const TrayLocalisationOptions& options);

// An edge found: the model point, the edge's normal in the image (toward the face) and a point of
// the edge.
struct EdgeSeen {
  Eigen::Vector3d p_T;
  Eigen::Vector2d normal;
  Eigen::Vector2d at;
  Kind kind;
  double weight;
};

// What the fit holds fixed while it steps: the edges found and the face's points.
struct Observations {
  std::vector<EdgeSeen> edges;
  std::vector<const DepthPoint*> face;
  int searched = 0;  // edge samples in the image
};

// The edges of `models` at X_CT, searched `window_px` either way of their prediction, and every
// `stride`-th of the depth points that see the face `band` (plus their own lateral reach) away
// from its edges. With `band` < 0, the rough choice for a pose still far off: the points whose
// own position lies on the face (which favours points whose noise keeps them there).
Observations Observe(const FitInputs& in, const Eigen::Isometry3d& X_CT,
                     const std::vector<EdgeModel>& models, double window_px, double band,
                     int stride);

// The precise fit: depth points on the top face and edges along the predicted rims and outline.
struct PoseFit {
  bool ok = false;
  std::string reason;
  Eigen::Isometry3d X_CT = Eigen::Isometry3d::Identity();
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();
  int plane_points = 0, rim_points = 0, outline_points = 0, edge_samples = 0;
  double plane_rms = 0, edge_rms_px = 0;
};

PoseFit FitTrayPose(const FitInputs& in, const Eigen::Isometry3d& X_CT_start, double uncertainty);

// Largest 1-sigma of the translation (metres) and of the rotation (radians) of a pose covariance.
std::pair<double, double> PoseSigmas(const Eigen::Matrix<double, 6, 6>& covariance);

// X * exp(d), d = (rotation, translation) in the frame of X.
Eigen::Isometry3d Perturbed(const Eigen::Isometry3d& X, const Eigen::Matrix<double, 6, 1>& d);

// Tukey's biweight of a residual `r` in units of the scale, cut at `c`.
inline double TukeyWeight(double r, double c) {
  if (std::abs(r) >= c) return 0;
  const double t = 1 - (r / c) * (r / c);
  return t * t;
}

// Median of `values` (reordered); 0 when empty.
double Median(std::vector<double>* values);

}  // namespace traytwin::perception::tray_internal

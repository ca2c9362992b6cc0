#pragma once
/// From detections and the tray prior to one point segment per hole (paper, section 2):
/// a virtual 3D box on every hole (footprint 6 cm x 6 cm, up to the highest point a part can
/// reach), a 3D box behind every 2D detection (its pixels within the depth range of a part),
/// their union cropping the scene, then region growing on distance from the point nearest the
/// hole's axis, which drops the tray and neighbouring parts. With `crop: mask`, a detection's
/// mask is the crop instead. Only pixels inside the boxes' image footprints are back-projected.

#include <Eigen/Geometry>
#include <array>
#include <opencv2/core.hpp>
#include <vector>

#include "perception/cell_thresholds.h"
#include "perception/coarse_pose.h"
#include "perception/detector.h"
#include "perception/frame.h"
#include "perception/options.h"
#include "perception/tray_prior.h"

namespace traytwin::perception {

/// The points of a frame in the tray frame T (z up from the top surface), for the pixels of
/// `roi` only.
class TrayPointImage {
 public:
  TrayPointImage(const Frame& frame, const Eigen::Isometry3d& X_WT, cv::Rect roi);
  cv::Rect roi() const { return roi_; }
  /// False where the pixel has no depth or lies outside the roi.
  bool Valid(int u, int v) const;
  /// Point of pixel (u, v), in T; requires Valid(u, v).
  Eigen::Vector3d At(int u, int v) const;

 private:
  cv::Rect roi_;
  cv::Mat points_;  // CV_32FC3 over roi
  cv::Mat valid_;   // CV_8UC1 over roi
};

struct HoleSegment {
  std::array<int, 2> hole{};
  std::vector<Eigen::Vector3d> points_W;  ///< the part's points, world frame
  std::vector<int> detections;            ///< indices of the detections associated with it
  /// Horizontal distance from the hole centre of the region growing's seed (in T), metres;
  /// negative when no point stood above the tray near the hole.
  double seed_offset = -1;
};

/// The hole each detection belongs to (index into tray.holes), or -1: the hole nearest the
/// mean of its points more than `clearance` above the tray, or, where it has no depth, the hole
/// whose centre lifted by `lift / 2` (a part's height above the tray) projects nearest the
/// box's centre.
std::vector<int> AssociateDetections(const std::vector<Detection>& detections,
                                     const TrayPointImage& points, const Frame& frame,
                                     const TrayPrior& tray, double lift, double clearance);

/// Image rectangle covering every hole's virtual box (the pixels worth back-projecting).
cv::Rect VirtualBoxesFootprint(const Frame& frame, const TrayPrior& tray, const PartDims& part,
                               const SegmentationOptions& options, double max_lean);

/// The segment of hole `h` by the paper's region growing (grouping: region_growing), with the
/// hole's clearance and growing distance.
HoleSegment SegmentHole(int h, const Frame& frame, const TrayPrior& tray, const PartDims& part,
                        double max_lean, const TrayPointImage& points,
                        const std::vector<Detection>& detections,
                        const std::vector<int>& detection_hole, const SegmentationOptions& options,
                        const HoleThresholds& thresholds);

/// Which detections belong to hole `h`, and whether its crop is their masks (crop: mask with
/// a mask on each).
std::vector<int> DetectionsOf(int h, const std::vector<int>& detection_hole);
bool CropsByMask(const std::vector<int>& mine, const std::vector<Detection>& detections,
                 const SegmentationOptions& options);

/// Height above the tray's top that no part of `part` in `tray`'s holes can exceed.
double TopLimit(const TrayPrior& tray, const PartDims& part, double max_lean);

}  // namespace traytwin::perception

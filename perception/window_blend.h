#pragma once
/// What a window matcher does to a small part's depth, as perception predicts it.
///
/// A stereo camera that matches windows (the D415's 9 x 9 census) gives each pixel the one
/// disparity that best shifts its whole window. Where the window's surfaces lie within the
/// matcher's resolution of each other (their disparities span less than kBlendSpanPx), that is
/// about their mean disparity over the window, so a part no wider than the window reads as if
/// drawn toward the tray around it: at 1 m, a 10 mm pin standing 15 mm out of its hole spans
/// 0.8 px of disparity against the tray's top, and its samples read 2 to 6 mm deep. Where the
/// window spans a step the matcher resolves (kBlendSpanPx or more: nearer cells, taller parts),
/// it takes one surface's disparity, and the part's edge is widened instead.
///
/// For a pose of the part, WindowBlend renders the disparity the cell's geometry gives around
/// it (the part, and behind it the tray's top, its hole's wall and floor), averages it over each
/// sample's window as the matcher would, and gives each sample the offset along its line of
/// sight from the surface its pixel sees to that blended depth. The fit then compares each
/// sample with where the sensor puts it (icp.h, IcpSensor::blend). The matcher's weighting of
/// the window by texture (where the dots fall) is unknown and taken as even. One WindowBlend
/// serves one fit on one thread (it keeps the tray's rendered depth between calls).

#include <Eigen/Geometry>
#include <vector>

#include "perception/camera.h"
#include "perception/coarse_pose.h"
#include "perception/model_cloud.h"

namespace traytwin::perception {

/// A window whose disparities span less than this (pixels) is matched as one surface at their
/// mean; a larger step is resolved by the matcher's search over whole disparities (its cost
/// has one minimum per surface, about a pixel apart at the least, the dot pattern's width).
inline constexpr double kBlendSpanPx = 2.0;

/// The cell around one part, as the frame places it.
struct BlendScene {
  const CameraInfo* camera = nullptr;
  Eigen::Isometry3d X_WT = Eigen::Isometry3d::Identity();  ///< the tray's top surface, z up
  Eigen::Vector3d hole_W = Eigen::Vector3d::Zero();        ///< centre of the hole's top edge
  double hole_radius = 0;
  double hole_depth = 0;
  PartDims part;
  /// The part's surface samples (part frame) for a part that is not a cylinder; null: the
  /// closed cylinder of `part`.
  const ModelCloud* cloud = nullptr;
  double baseline = 0.055;  ///< the stereo baseline, metres
  int window_px = 1;        ///< the matcher's window side, odd (1: no blend)
};

class WindowBlend {
 public:
  explicit WindowBlend(const BlendScene& scene);

  /// For each sample (world), the offset from the point its pixel sees on the cell's surfaces
  /// with the part at X_WP to where the matcher's window puts it: along the sample's line of
  /// sight, the blended depth less that point's (positive: deeper). Zero for a sample outside
  /// the part's image, behind the camera, or whose window spans a resolved step.
  void Offsets(const Eigen::Isometry3d& X_WP, const std::vector<Eigen::Vector3d>& samples_W,
               std::vector<Eigen::Vector3d>* offsets_W) const;

  /// The planar depth the cell's surfaces give at pixel (u, v) with the part at X_WP, and the
  /// depth the window centred there reads (metres; 0 where nothing is met). For tests and
  /// reports.
  void DepthAt(const Eigen::Isometry3d& X_WP, int u, int v, double* surface, double* blended) const;

  int window() const { return scene_.window_px; }

 private:
  struct Patch;
  Patch Render(const Eigen::Isometry3d& X_WP, int u0, int v0, int u1, int v1) const;
  bool Bounds(const Eigen::Isometry3d& X_WP, int* u0, int* v0, int* u1, int* v1) const;
  double PartDepth(const Eigen::Isometry3d& X_PW, const Eigen::Vector3d& o_W,
                   const Eigen::Vector3d& d_W) const;
  double TrayDepth(const Eigen::Vector3d& o_W, const Eigen::Vector3d& d_W) const;

  // the tray's depth behind the part, kept over the last region rendered: it does not move
  // with the part, and a fit asks for one pose after another over the same pixels
  struct TrayCache {
    int u0 = 0, v0 = 0, u1 = 0, v1 = 0;
    std::vector<double> depth;
  };
  const TrayCache& TrayOver(int u0, int v0, int u1, int v1) const;

  BlendScene scene_;
  mutable TrayCache tray_;
  Eigen::Isometry3d X_CW_ = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_TW_ = Eigen::Isometry3d::Identity();
  Eigen::Vector3d hole_T_ = Eigen::Vector3d::Zero();
  double splat_ = 0;  ///< a cloud sample's share of the surface, as a radius (metres)
};

}  // namespace traytwin::perception

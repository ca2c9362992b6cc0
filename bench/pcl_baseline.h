#pragma once
// A plain PCL implementation of the paper's pose stages, as the baseline traytwin's own is
// measured against: pcl::SACSegmentation for the axis line (4 mm) and the plane parallel to it
// (2 mm), the paper's starting frame from the same two starts traytwin uses (the line's axis
// and the tray's normal, both centred on the part), and pcl::IterativeClosestPoint with the
// paper's stop rules, the better fit kept. What PCL has no stage for (the noise weights, the
// hole prior, the outline refinement) it does without. This is the only file
// that includes PCL; it is compiled with PCL_NO_PRECOMPILE and without OpenMP, PCL's fastest
// honest configuration for clouds this small.

#include <Eigen/Geometry>
#include <memory>
#include <vector>

#include "perception/coarse_pose.h"
#include "perception/model_cloud.h"

namespace traytwin::bench {

struct BaselinePose {
  bool ok = false;
  Eigen::Isometry3d start = Eigen::Isometry3d::Identity();  ///< the coarse pose ICP began at
  Eigen::Isometry3d X_WP = Eigen::Isometry3d::Identity();
};

class PclBaseline {
 public:
  /// Builds the model cloud's search tree once (as traytwin does), in the model frame.
  explicit PclBaseline(const perception::ModelCloud& model);
  ~PclBaseline();

  BaselinePose Estimate(const std::vector<Eigen::Vector3d>& segment_W, const Eigen::Vector3d& up_W,
                        const Eigen::Vector3d& camera_W, const PartDims& part) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace traytwin::bench

#pragma once
/// The coarse pose of one part from its segment, before ICP (paper, section 3.1 and Fig. 7).
///
/// RANSAC fits the central axis as a line (4 mm) and the plane parallel to it (2 mm). The ICP
/// starting frame is the paper's: Z' the plane's normal (toward the camera), Y' = Z' x the axis
/// direction, X' = Y' x Z', origin at the centroid of the segment; the part frame P has the
/// axis as z, so P = (Y', Z', X'). Alternatives: the principal direction (PCA) as the axis.
/// With `centre_origin`, the origin moves onto the axis of a cylinder of the part's radius
/// fitted to the side points, at half the part's length below its top.

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "common/part_dims.h"
#include "common/rng.h"
#include "perception/options.h"
#include "perception/shape_fit.h"

namespace traytwin::perception {

struct CoarsePose {
  bool ok = false;
  std::string reason;  ///< why not, when not ok
  Eigen::Isometry3d X_WP = Eigen::Isometry3d::Identity();
  LineFit line;
  PlaneFit plane;
};

/// `up_W`: the tray's normal (the axis is turned to point along it, out of the hole);
/// `camera_W`: the camera's position (the plane normal is turned toward it); `line_inlier` and
/// `plane_inlier`: the RANSAC distances (the options' or the cell's, cell_thresholds.h). With
/// `axis_W` given, it replaces the line fit as the axis direction (the plane is still fitted).
CoarsePose EstimateCoarsePose(const std::vector<Eigen::Vector3d>& segment_W,
                              const Eigen::Vector3d& up_W, const Eigen::Vector3d& camera_W,
                              const PartDims& part, const CoarsePoseOptions& options,
                              double line_inlier, double plane_inlier, Rng& rng,
                              const Eigen::Vector3d* axis_W = nullptr);

/// The `centre_origin` step: from the centroid of the segment (`*origin_io` on entry) to the
/// part's centre, on the axis of a cylinder of the part's radius fitted to the side points, half
/// the part's length below its top; with `fit_cylinder` the axis direction (`*axis_io`) is
/// refined by that fit too.
void CentreOnPart(const std::vector<Eigen::Vector3d>& segment_W, const Eigen::Vector3d& up_W,
                  const Eigen::Vector3d& normal, const PartDims& part, bool fit_cylinder,
                  Eigen::Vector3d* axis_io, Eigen::Vector3d* origin_io);

/// The paper's frame as a part pose: z along `axis`, y along the plane normal, origin `origin`.
Eigen::Isometry3d PaperFrame(const Eigen::Vector3d& axis, const Eigen::Vector3d& plane_normal,
                             const Eigen::Vector3d& origin);

}  // namespace traytwin::perception

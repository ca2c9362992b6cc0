#pragma once
/// Back-projection of depth pixels to 3D points (Drake's DepthImageToPointCloud, for the
/// 16-bit frames of frame.h). Pixels without depth (0) produce no point: the output never
/// holds NaN.

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "perception/frame.h"

namespace traytwin::perception {

/// Points in the world frame for every pixel inside `roi` (image coordinates, clipped to the
/// image) whose depth is valid and, when `mask` is not empty, whose mask value equals
/// `mask_id`.
std::vector<Eigen::Vector3d> BackProject(const Frame& frame, cv::Rect roi = {},
                                         const cv::Mat& mask = {}, int mask_id = 0);

}  // namespace traytwin::perception

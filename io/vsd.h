#pragma once
/// BOP19's Visible Surface Discrepancy (VSD; Hodan et al., "On Evaluation of 6D Object Pose
/// Estimation", 2016, and "BOP Challenge 2019"; the reference is the BOP toolkit's
/// bop_toolkit_lib/pose_error.vsd with visibility.estimate_visib_mask_gt/_est in mode 'bop19').
///
/// The model is rendered at the estimated and at the true pose into distance images (metres
/// from the camera centre along each pixel's ray; 0 where the model does not cover the pixel).
/// With the frame's own distance image D (0 where it has no depth) and the tolerance delta:
///  - a pixel of the true rendering G is visible where G > 0 and (G - D <= delta or D = 0);
///  - a pixel of the estimated rendering E is visible where E > 0 and (E - D <= delta or D = 0),
///    or where E > 0 and the pixel is visible in G;
///  - over the union U of the two visible sets and their intersection I, the error at tau is
///    (|{p in I : |G - E| / diameter >= tau}| + |U| - |I|) / |U|, and 1 when U is empty.
/// VSD needs no symmetries: what it compares is what the camera sees.

#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <vector>

#include "common/mesh.h"
#include "perception/camera.h"

namespace traytwin::io {

/// BOP19's misalignment tolerance delta.
inline constexpr double kBopVsdDelta = 0.015;

/// The distance image of `mesh` (in the part frame, metres) placed in the camera C at `X_CP`, over
/// the window `window` of the image: `window.height` x `window.width` CV_64FC1, pixel (u, v) of
/// the image at (u - window.x, v - window.y). Pixel centres at integer coordinates, as the
/// camera's intrinsics take them; the nearest surface wins. Faces with a vertex less than 1 mm in
/// front of the camera's plane are left out.
cv::Mat RenderDistance(const TriangleMesh& mesh, const perception::CameraIntrinsics& K,
                       const Eigen::Isometry3d& X_CP, const cv::Rect& window);

/// The pixels `mesh` may cover at either pose: the bounding box of its projected vertices, one
/// pixel wider each side, within the image; empty when a vertex lies less than 1 mm in front of
/// the camera's plane in either pose.
cv::Rect VsdWindow(const TriangleMesh& mesh, const perception::CameraIntrinsics& K,
                   const Eigen::Isometry3d& X_CP_est, const Eigen::Isometry3d& X_CP_true);

/// VSD at each of `taus` (fractions of `diameter`) for the part `mesh` at the estimated and true
/// poses in the camera C. `depth_test`: the frame's depth, CV_16UC1 of the intrinsics' size in
/// units of `depth_scale` metres, 0 where there is none. Every error is 1 where VsdWindow is
/// empty (the part at or behind the camera's plane in a pose).
std::vector<double> Vsd(const TriangleMesh& mesh, const perception::CameraIntrinsics& K,
                        const Eigen::Isometry3d& X_CP_est, const Eigen::Isometry3d& X_CP_true,
                        const cv::Mat& depth_test, double depth_scale, double delta,
                        const std::vector<double>& taus, double diameter);

}  // namespace traytwin::io

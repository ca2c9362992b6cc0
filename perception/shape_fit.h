#pragma once
/// Robust fits of simple shapes to small, noisy clouds: the part's central axis as a RANSAC
/// line, the plane parallel to it, principal directions, and the axis of a cylinder of known
/// radius. Random sampling draws from the caller's seeded generator, so results repeat.

#include <Eigen/Core>
#include <vector>

#include "common/rng.h"

namespace traytwin::perception {

struct LineFit {
  bool ok = false;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();       ///< on the line (inliers' centroid)
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();  ///< unit
  int inliers = 0;
};

/// RANSAC line: two-point samples, the one with most points within `inlier` distance, refined
/// by the principal direction of its inliers. ok = false with fewer than 2 points.
LineFit FitLineRansac(const std::vector<Eigen::Vector3d>& points, double inlier, int iterations,
                      Rng& rng);

struct PlaneFit {
  bool ok = false;
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  ///< unit, perpendicular to the direction
  double offset = 0;                                  ///< normal . x = offset on the plane
  int inliers = 0;
};

/// RANSAC plane containing `direction` (unit): one point and `direction` span each candidate
/// with a second point; refined by least squares over the inliers within the planes that
/// contain `direction`.
PlaneFit FitPlaneParallelRansac(const std::vector<Eigen::Vector3d>& points,
                                const Eigen::Vector3d& direction, double inlier, int iterations,
                                Rng& rng);

/// Centroid and the unit eigenvector of the largest variance.
void PrincipalAxis(const std::vector<Eigen::Vector3d>& points, Eigen::Vector3d* centroid,
                   Eigen::Vector3d* direction);

struct CylinderAxis {
  bool ok = false;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();       ///< on the axis
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();  ///< unit
  double rms = 0;                                        ///< radial error, metres
};

/// The axis (direction and position) of a cylinder of known `radius` through `points` on its
/// side: least squares of the radial error, Gauss-Newton from the guesses. Unlike a line or
/// principal-direction fit, it uses the curvature of the side, so it holds for a short, wide
/// patch of surface.
CylinderAxis FitCylinderAxis(const std::vector<Eigen::Vector3d>& points, double radius,
                             const Eigen::Vector3d& direction_guess,
                             const Eigen::Vector3d& point_guess);

/// Point on the axis of a cylinder of `radius` along `direction` (unit) that best fits
/// `points` on its surface (least squares of the radial error, Gauss-Newton from `guess`).
Eigen::Vector3d FitCylinderAxisPoint(const std::vector<Eigen::Vector3d>& points,
                                     const Eigen::Vector3d& direction, double radius,
                                     const Eigen::Vector3d& guess);

}  // namespace traytwin::perception

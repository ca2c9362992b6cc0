#pragma once
/// The part model as a point cloud with normals, sampled uniformly over its surface, in the
/// part frame (origin at the middle of the axis, z along the axis).

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "common/mesh.h"

namespace traytwin::perception {

struct ModelCloud {
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector3d> normals;  ///< unit, outward
  /// Per point, the direction the surface curves in, times its curvature (1/m; zero where it
  /// is flat); empty when unknown (a mesh: its faces are flat). A noisy sample's nearest model
  /// point lies on average outward of where it came from by (noise along that direction)^2
  /// times the curvature / 2, which ICP expects (icp.h).
  std::vector<Eigen::Vector3d> bend;
};

/// `count` points on a closed cylinder (side and both caps), area-weighted, from `seed`.
ModelCloud SampleCylinder(double radius, double length, int count, uint64_t seed);

/// `count` points on a triangle mesh, area-weighted, with the faces' normals.
ModelCloud SampleMesh(const TriangleMesh& mesh, int count, uint64_t seed);

}  // namespace traytwin::perception

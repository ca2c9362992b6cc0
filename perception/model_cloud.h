#pragma once
/// The part model as a point cloud with normals, sampled uniformly over its surface, in the
/// part frame (origin at the middle of the axis, z along the axis).

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "common/mesh.h"

namespace traytwin::perception {

struct ModelCloud {
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector3d> normals;  ///< unit, outward
};

/// `count` points on a closed cylinder (side and both caps), area-weighted, from `seed`.
ModelCloud SampleCylinder(double radius, double length, int count, uint64_t seed);

/// `count` points on a triangle mesh, area-weighted, with the faces' normals.
ModelCloud SampleMesh(const TriangleMesh& mesh, int count, uint64_t seed);

}  // namespace traytwin::perception

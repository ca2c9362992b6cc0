#pragma once
/// The tray's visible surface as one closed triangle mesh in the tray frame T (top surface at
/// z = 0, bottom at z = -thickness): the top face with round blind holes, the hole walls and
/// floors, the sides and the bottom. Collisions use separate per-hole boxes (see mjcf_builder):
/// MuJoCo collides a mesh as its convex hull, which would fill the holes.

#include "common/mesh.h"
#include "sim/scene.h"

namespace traytwin::sim {

/// `segments` (a multiple of 8) flat pieces make each hole's circle.
TriangleMesh BuildTrayMesh(const TrayConfig& tray, int segments = 48);

/// Half extents of the tray block in x and y.
Eigen::Vector2d TrayHalfExtents(const TrayConfig& tray);

}  // namespace traytwin::sim

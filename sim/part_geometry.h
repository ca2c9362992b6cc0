#pragma once
/// The part's shape as the simulator and perception use it: bounding cylinder and, for mesh
/// parts, the triangles in the part frame (origin at the middle of the axis, z along it).

#include <optional>
#include <string>

#include "common/assets.h"
#include "common/mesh.h"
#include "sim/scene.h"
#include "sim/tilt_geometry.h"

namespace traytwin::sim {

struct PartGeometry {
  PartDims dims;
  /// Set for mesh parts: vertices in metres in the part frame.
  std::optional<TriangleMesh> mesh;
  /// The file the mesh came from.
  std::string mesh_path;
};

/// Finds a mesh named in a scene: as given when absolute, else in `base_dir`, else in assets/.
/// Returns an empty string when none exists.
std::string FindMeshFile(const std::string& name, const std::string& base_dir);

/// Cylinder dimensions, or the mesh loaded, scaled and centred on its bounding box in x, y
/// and z. Throws InputError for a missing or unreadable mesh (naming `part.mesh`).
PartGeometry ResolvePartGeometry(const PartConfig& part, const std::string& base_dir,
                                 const std::string& scene_file = "", int mesh_line = 0);

}  // namespace traytwin::sim

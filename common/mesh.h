#pragma once
/// Triangle meshes from STL (binary or ASCII) and Wavefront OBJ files.

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace traytwin {

struct TriangleMesh {
  std::vector<Eigen::Vector3d> vertices;
  /// Counter-clockwise seen from outside.
  std::vector<std::array<int, 3>> faces;

  /// Axis-aligned bounds; both zero for an empty mesh.
  Eigen::Vector3d Min() const;
  Eigen::Vector3d Max() const;
  /// Signed volume (positive for a closed mesh with outward faces).
  double Volume() const;
  /// Surface area.
  double Area() const;
};

/// Reads an .stl or .obj file (by extension, case-insensitive) and multiplies the
/// coordinates by `scale`. Throws InputError naming the file (and line for text formats) when
/// the file is missing, malformed, or holds no triangle.
TriangleMesh LoadMesh(const std::string& path, double scale = 1.0);

/// Writes an ASCII OBJ file as WriteOutputFile does (common/output_file.h); throws IoError when
/// it cannot be written.
void SaveObj(const TriangleMesh& mesh, const std::string& path);

}  // namespace traytwin

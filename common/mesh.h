#pragma once
/// Triangle meshes from STL (binary or ASCII) and Wavefront OBJ files.

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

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
/// the file is missing, not a regular file (a FIFO is refused, never waited on), malformed or
/// truncated (a binary STL whose size is not the one its triangle count gives, an ASCII STL
/// without `endsolid`), holds a NaN or infinite coordinate, a face index that names no vertex,
/// or no triangle.
TriangleMesh LoadMesh(const std::string& path, double scale = 1.0);

/// The same for the bytes of a mesh file; `name` gives the format (by its extension) and
/// stands for the file in messages. Safe on arbitrary bytes: nothing is allocated for a count
/// before the data holding it is known to be there.
TriangleMesh ParseMesh(const std::string& data, const std::string& name, double scale = 1.0);

/// Writes an ASCII OBJ file as WriteOutputFile does (common/output_file.h); throws IoError when
/// it cannot be written.
void SaveObj(const TriangleMesh& mesh, const std::string& path);

/// A closed cylinder mesh along z, centred on the origin, with `segments` around.
TriangleMesh CylinderMesh(double radius, double length, int segments = 48);

}  // namespace traytwin

#include "sim/part_geometry.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "common/errors.h"
#include "common/input_checks.h"

namespace traytwin::sim {

namespace fs = std::filesystem;

namespace {

// Whether `p` exists; a name the system cannot look up (too long, say) does not.
bool Exists(const fs::path& p) {
  std::error_code ec;
  return fs::exists(p, ec);
}

}  // namespace

std::string FindMeshFile(const std::string& name, const std::string& base_dir) {
  if (name.empty()) return "";
  const fs::path p(name);
  if (p.is_absolute()) return Exists(p) ? name : "";
  for (const fs::path& dir : {fs::path(base_dir), fs::path(AssetsDir())}) {
    const fs::path candidate = dir / p;
    if (Exists(candidate)) return candidate.string();
  }
  return "";
}

PartGeometry ResolvePartGeometry(const PartConfig& part, const std::string& base_dir,
                                 const std::string& scene_file, int mesh_line) {
  PartGeometry g;
  if (part.shape == PartKind::kCylinder) {
    g.dims = {part.diameter / 2, part.length};
    return g;
  }
  if (part.mesh.empty()) {
    throw InputError(scene_file, mesh_line, "part.mesh",
                     "part.shape is mesh but no mesh file is named");
  }
  g.mesh_path = FindMeshFile(part.mesh, base_dir);
  if (g.mesh_path.empty()) {
    throw InputError(scene_file, mesh_line, "part.mesh",
                     "mesh file '" + Excerpt(part.mesh, 120) + "' not found (looked in '" +
                         (base_dir.empty() ? "." : base_dir) + "' and '" + AssetsDir() + "')");
  }
  TriangleMesh mesh;
  try {
    mesh = LoadMesh(g.mesh_path, part.mesh_scale);
  } catch (const InputError& e) {
    throw InputError(scene_file, mesh_line, "part.mesh", e.what());
  }
  const Eigen::Vector3d centre = 0.5 * (mesh.Min() + mesh.Max());
  double radius = 0;
  for (auto& v : mesh.vertices) {
    v -= centre;
    radius = std::max(radius, std::hypot(v.x(), v.y()));
  }
  g.dims = {radius, mesh.Max().z() - mesh.Min().z()};
  if (mesh.Volume() <= 0) {
    throw InputError(scene_file, mesh_line, "part.mesh",
                     "mesh '" + g.mesh_path + "' encloses no volume (open or inside-out)");
  }
  g.mesh = std::move(mesh);
  return g;
}

}  // namespace traytwin::sim

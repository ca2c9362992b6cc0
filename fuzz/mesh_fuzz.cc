// The mesh readers: the same bytes read as an STL file (binary or ASCII) and as an OBJ file. A
// mesh they return holds triangles whose corners are vertices of the mesh.

#include <cstdint>

#include "common/mesh.h"
#include "fuzz/fuzz_input.h"

namespace {

void LoadChecked(const std::string& path) {
  const traytwin::TriangleMesh mesh = traytwin::LoadMesh(path);
  TT_DEMAND(!mesh.faces.empty());
  const int n = static_cast<int>(mesh.vertices.size());
  for (const auto& face : mesh.faces) {
    for (const int v : face) TT_DEMAND(v >= 0 && v < n);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  traytwin::fuzz::ReadAsFile(data, size, "part.stl", LoadChecked);
  traytwin::fuzz::ReadAsFile(data, size, "part.obj", LoadChecked);
  return 0;
}

// The BOP export's model file, read as the BOP format describes it (an ASCII PLY whose vertex
// element names x y z and nx ny nz, and whose faces are `vertex_indices` lists of three, the
// names the BOP toolkit's inout.load_ply looks for): the mesh in millimetres, with unit outward
// vertex normals.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/mesh.h"
#include "io/datasets.h"

namespace traytwin::io {
namespace {

namespace fs = std::filesystem;

struct Ply {
  std::vector<std::string> vertex_properties;
  std::string face_property;
  std::vector<std::vector<double>> vertices;  // one value per vertex property
  std::vector<std::array<int, 3>> faces;
};

// Header lines up to end_header, then the vertex and face elements in that order.
Ply ReadAsciiPly(const fs::path& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "ply");
  size_t vertices = 0, faces = 0;
  std::string element;
  Ply ply;
  while (std::getline(in, line) && line != "end_header") {
    std::istringstream words(line);
    std::string word;
    words >> word;
    if (word == "format") {
      words >> word;
      EXPECT_EQ(word, "ascii");
    } else if (word == "element") {
      words >> element;
      (element == "vertex" ? vertices : faces) = [&] {
        size_t n = 0;
        words >> n;
        return n;
      }();
    } else if (word == "property" && element == "vertex") {
      std::string type, name;
      words >> type >> name;
      EXPECT_EQ(type, "float") << name;
      ply.vertex_properties.push_back(name);
    } else if (word == "property" && element == "face") {
      std::string list, count_type, index_type;
      words >> list >> count_type >> index_type >> ply.face_property;
      EXPECT_EQ(list + " " + count_type + " " + index_type, "list uchar int");
    }
  }
  for (size_t i = 0; i < vertices; ++i) {
    std::vector<double> v(ply.vertex_properties.size());
    for (double& x : v) in >> x;
    ply.vertices.push_back(v);
  }
  for (size_t i = 0; i < faces; ++i) {
    int corners = 0;
    std::array<int, 3> f{};
    in >> corners >> f[0] >> f[1] >> f[2];
    EXPECT_EQ(corners, 3);
    ply.faces.push_back(f);
  }
  EXPECT_TRUE(in) << "the file ends before its elements";
  return ply;
}

TEST(BopModel, PlyHoldsTheMeshInMillimetresWithUnitOutwardVertexNormals) {
  const TriangleMesh mesh = CylinderMesh(0.005, 0.03, 24);
  const fs::path dir = fs::temp_directory_path() / "traytwin_bop_model_test";
  fs::remove_all(dir);
  MakeDatasetWriter(DatasetFormat::kBop, dir.string(), {mesh, true})->Finish();
  const Ply ply = ReadAsciiPly(dir / "models" / "obj_000001.ply");
  ASSERT_EQ(ply.vertex_properties, (std::vector<std::string>{"x", "y", "z", "nx", "ny", "nz"}));
  EXPECT_EQ(ply.face_property, "vertex_indices");
  ASSERT_EQ(ply.vertices.size(), mesh.vertices.size());
  ASSERT_EQ(ply.faces, mesh.faces);
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    const std::vector<double>& v = ply.vertices[i];
    // written to a micrometre
    EXPECT_LT((Eigen::Vector3d(v[0], v[1], v[2]) - 1e3 * mesh.vertices[i]).norm(), 1e-6);
    const Eigen::Vector3d n(v[3], v[4], v[5]);
    EXPECT_NEAR(n.norm(), 1.0, 1e-6) << "vertex " << i;
    // outward: away from the centre of the (convex) cylinder, and with every face it touches
    EXPECT_GT(n.dot(mesh.vertices[i]), 0) << "vertex " << i;
  }
  for (const auto& f : mesh.faces) {
    const Eigen::Vector3d face_normal = (mesh.vertices[f[1]] - mesh.vertices[f[0]])
                                            .cross(mesh.vertices[f[2]] - mesh.vertices[f[0]])
                                            .normalized();
    for (int k : f) {
      const Eigen::Vector3d n(ply.vertices[k][3], ply.vertices[k][4], ply.vertices[k][5]);
      EXPECT_GT(n.dot(face_normal), 0) << "vertex " << k;
    }
  }
  // the caps' centres face straight out along the axis; the rims mostly sideways, as the side
  // faces (30 mm tall) outweigh the cap's thin fan triangles
  EXPECT_NEAR(ply.vertices[0][5], -1.0, 1e-6);
  EXPECT_NEAR(ply.vertices[1][5], 1.0, 1e-6);
  EXPECT_LT(std::fabs(ply.vertices[2][5]), 0.2);
}

}  // namespace
}  // namespace traytwin::io

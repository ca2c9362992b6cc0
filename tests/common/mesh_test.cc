#include "common/mesh.h"

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <regex>

#include <gtest/gtest.h>

#include "common/errors.h"

namespace traytwin {
namespace {

namespace fs = std::filesystem;

// A unit cube, 12 outward triangles.
TriangleMesh Cube() {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i) m.vertices.emplace_back(i & 1, (i >> 1) & 1, (i >> 2) & 1);
  m.faces = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
             {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  return m;
}

std::string TempPath(const std::string& name) {
  return (fs::temp_directory_path() / ("traytwin_mesh_test_" + name)).string();
}

void WriteBinaryStl(const TriangleMesh& m, const std::string& path) {
  std::ofstream out(path, std::ios::binary);
  char header[80] = "solid but binary";
  out.write(header, 80);
  const uint32_t n = m.faces.size();
  out.write(reinterpret_cast<const char*>(&n), 4);
  for (const auto& f : m.faces) {
    float rec[12] = {0, 0, 0};
    for (int k = 0; k < 3; ++k) {
      for (int i = 0; i < 3; ++i) rec[3 + 3 * k + i] = static_cast<float>(m.vertices[f[k]][i]);
    }
    out.write(reinterpret_cast<const char*>(rec), 48);
    const uint16_t attr = 0;
    out.write(reinterpret_cast<const char*>(&attr), 2);
  }
}

TEST(Mesh, CubeVolumeAndArea) {
  EXPECT_NEAR(Cube().Volume(), 1.0, 1e-12);
  EXPECT_NEAR(Cube().Area(), 6.0, 1e-12);
}

TEST(Mesh, ObjRoundTripWithScale) {
  const std::string path = TempPath("cube.obj");
  SaveObj(Cube(), path);
  const TriangleMesh m = LoadMesh(path, 0.001);
  EXPECT_EQ(m.faces.size(), 12u);
  EXPECT_NEAR(m.Volume(), 1e-9, 1e-15);
  EXPECT_NEAR(m.Max().z(), 0.001, 1e-12);
}

TEST(Mesh, BinaryStlWhoseHeaderSaysSolid) {
  const std::string path = TempPath("cube.stl");
  WriteBinaryStl(Cube(), path);
  const TriangleMesh m = LoadMesh(path);
  EXPECT_EQ(m.faces.size(), 12u);
  EXPECT_NEAR(m.Volume(), 1.0, 1e-6);
}

TEST(Mesh, AsciiStl) {
  const std::string path = TempPath("tri.STL");
  std::ofstream(path) << "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
                         "vertex 0 1 0\nendloop\nendfacet\nendsolid t\n";
  const TriangleMesh m = LoadMesh(path);
  ASSERT_EQ(m.faces.size(), 1u);
  EXPECT_NEAR(m.Area(), 0.5, 1e-12);
}

TEST(Mesh, ProjectAssetIsClosedAndSized) {
  const TriangleMesh m = LoadMesh(std::string(TRAYTWIN_SOURCE_DIR) + "/assets/pin_10x30_chamfered.obj", 1e-3);
  EXPECT_NEAR(m.Max().z() - m.Min().z(), 0.030, 1e-9);
  EXPECT_NEAR(m.Max().x() - m.Min().x(), 0.010, 1e-9);
  // a 10 x 30 mm cylinder less two 1 mm chamfers, to within the 48-facet polygon's area
  const double cylinder = M_PI * 25e-6 * 0.030;
  EXPECT_NEAR(m.Volume(), cylinder, 0.02 * cylinder);
}

TEST(Mesh, BadFilesNameFileAndLine) {
  const std::string bad = TempPath("bad.obj");
  std::ofstream(bad) << "v 0 0 0\nv 1 0 0\nf 1 2 9\n";
  try {
    LoadMesh(bad);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_TRUE(std::regex_search(e.what(), std::regex(R"(bad\.obj:3: face index 9 refers to no vertex)"))) << e.what();
  }
  EXPECT_THROW(LoadMesh(TempPath("missing.obj")), InputError);
  EXPECT_THROW(LoadMesh(TempPath("part.ply")), InputError);
  const std::string empty = TempPath("empty.obj");
  std::ofstream(empty) << "# nothing\n";
  EXPECT_THROW(LoadMesh(empty), InputError);
}

}  // namespace
}  // namespace traytwin

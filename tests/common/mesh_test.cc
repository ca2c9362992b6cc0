#include "common/mesh.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <regex>

#include "common/errors.h"
#include "tests/common/input_errors.h"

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
  const TriangleMesh m =
      LoadMesh(std::string(TRAYTWIN_SOURCE_DIR) + "/assets/pin_10x30_chamfered.obj", 1e-3);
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
    EXPECT_TRUE(
        std::regex_search(e.what(), std::regex(R"(bad\.obj:3: face index 9 refers to no vertex)")))
        << e.what();
  }
  EXPECT_THROW(LoadMesh(TempPath("missing.obj")), InputError);
  EXPECT_THROW(LoadMesh(TempPath("part.ply")), InputError);
  const std::string empty = TempPath("empty.obj");
  std::ofstream(empty) << "# nothing\n";
  EXPECT_THROW(LoadMesh(empty), InputError);
}

// The message of the InputError that loading `path` throws.
std::string LoadError(const std::string& path) {
  return test_files::ErrorWithoutBlocking(path, [path] { LoadMesh(path); });
}

std::string ParseError(const std::string& bytes, const std::string& name) {
  return test_files::ErrorOf([&] { ParseMesh(bytes, name); });
}

TEST(Mesh, NonRegularFilesAreRefusedWithoutWaiting) {
  using ::testing::HasSubstr;
  const std::string fifo = test_files::MakeFifo("part.stl");
  ASSERT_FALSE(fifo.empty());
  EXPECT_THAT(LoadError(fifo), HasSubstr("traytwin_fifo_part.stl: not a regular file (a FIFO)"));
  const std::string dir = TempPath("dir.obj");
  fs::create_directories(dir);
  EXPECT_THAT(LoadError(dir), HasSubstr("dir.obj: not a regular file (a directory)"));
}

TEST(Mesh, BinaryStlCountIsCheckedAgainstTheSize) {
  using ::testing::HasSubstr;
  std::string stl(84, '\0');
  const uint32_t huge = 0xFFFFFFFF;  // 4 billion triangles in an 84-byte file
  std::memcpy(&stl[80], &huge, 4);
  EXPECT_THAT(
      ParseError(stl, "huge.stl"),
      HasSubstr("huge.stl: binary STL is truncated: its header announces 4294967295 triangles"));
  // a whole cube, then one byte cut off or added
  const std::string path = TempPath("cube_cut.stl");
  WriteBinaryStl(Cube(), path);
  std::ifstream in(path, std::ios::binary);
  const std::string whole((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_EQ(whole.size(), 84u + 12 * 50);
  EXPECT_THAT(ParseError(whole.substr(0, whole.size() - 1), "cut.stl"),
              HasSubstr("cut.stl: binary STL is truncated"));
  EXPECT_THAT(ParseError(whole + "x", "long.stl"),
              HasSubstr("long.stl: binary STL holds 1 bytes after the 12 triangles"));
  EXPECT_THAT(ParseError("solid", "short.stl"), HasSubstr("ASCII STL is truncated"));
  EXPECT_THAT(ParseError("xyz", "tiny.stl"), HasSubstr("tiny.stl: not an STL file"));
}

TEST(Mesh, NonFiniteVerticesAreRefused) {
  using ::testing::HasSubstr;
  const std::string path = TempPath("nan.stl");
  TriangleMesh m = Cube();
  m.vertices[3].x() = NAN;
  WriteBinaryStl(m, path);
  EXPECT_THAT(LoadError(path),
              HasSubstr("nan.stl: triangle 1 has a non-finite vertex (NaN or inf)"));
  EXPECT_THAT(ParseError("v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n", "n.obj"),
              HasSubstr("n.obj:2: expected 'v x y z' with finite numbers"));
  EXPECT_THAT(ParseError("v 0 0 0\nv 1e999 0 0\nv 0 1 0\nf 1 2 3\n", "inf.obj"),
              HasSubstr("inf.obj:2: expected 'v x y z'"));
  // finite in the file, infinite once scaled
  try {
    ParseMesh("v 0 0 0\nv 1e308 0 0\nv 0 1 0\nf 1 2 3\n", "big.obj", 1e3);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(),
                HasSubstr("big.obj: a coordinate times the scale is not a finite number"));
  }
}

TEST(Mesh, TruncatedOrInconsistentTextIsRefused) {
  using ::testing::HasSubstr;
  const std::string facet =
      "facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 "
      "0\nendloop\nendfacet\n";
  EXPECT_EQ(ParseError("solid t\n" + facet + "endsolid t\n", "ok.stl"), "no error");
  EXPECT_THAT(ParseError("solid t\n" + facet, "cut.stl"),
              HasSubstr("cut.stl:8: ASCII STL is truncated"));
  EXPECT_THAT(
      ParseError("solid t\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nvertex 1 1 0\n",
                 "four.stl"),
      HasSubstr("four.stl:6: a facet must have exactly 3 vertices"));
  EXPECT_THAT(ParseError("v 0 0 0\nf 1 1 -5\n", "neg.obj"),
              HasSubstr("neg.obj:2: face index -5 refers to no vertex"));
  EXPECT_THAT(ParseError("v 0 0 0\nf 1 1 99999999999999999999\n", "big.obj"),
              HasSubstr("big.obj:2: bad face index"));
  const std::string token(1000, '7');
  const std::string message = ParseError("v 0 0 0\nf 1 1 x" + token + "\n", "long.obj");
  EXPECT_THAT(message, HasSubstr("bad face index 'x777"));
  EXPECT_LT(message.size(), 120u) << message;
}

}  // namespace
}  // namespace traytwin

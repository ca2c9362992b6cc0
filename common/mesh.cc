#include "common/mesh.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>

#include "common/errors.h"
#include "common/input_checks.h"
#include "common/output_file.h"
#include "common/units.h"

namespace traytwin {
namespace {

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// Every vertex index must fit an int.
void CheckVertexCount(const TriangleMesh& mesh, const std::string& path, int line_no) {
  if (mesh.vertices.size() >= static_cast<size_t>(std::numeric_limits<int>::max())) {
    throw InputError(path, line_no, "", "more vertices than a mesh may hold");
  }
}

TriangleMesh ParseBinaryStl(const std::string& data, const std::string& path) {
  uint32_t count = 0;
  std::memcpy(&count, data.data() + 80, 4);
  // the count is checked against the size before anything is allocated for it
  const uint64_t expected = 84 + 50ull * count;
  if (data.size() < expected) {
    throw InputError(path, 0, "",
                     "binary STL is truncated: its header announces " + std::to_string(count) +
                         " triangles (" + std::to_string(expected) + " bytes), the file holds " +
                         std::to_string(data.size()) + " bytes");
  }
  if (data.size() > expected) {
    throw InputError(path, 0, "",
                     "binary STL holds " + std::to_string(data.size() - expected) +
                         " bytes after the " + std::to_string(count) +
                         " triangles its header announces");
  }
  TriangleMesh mesh;
  mesh.vertices.reserve(3ull * count);
  mesh.faces.reserve(count);
  for (uint32_t t = 0; t < count; ++t) {
    const char* rec = data.data() + 84 + 50ull * t + 12;  // skip the facet normal
    std::array<int, 3> face{};
    for (int k = 0; k < 3; ++k) {
      float xyz[3];
      std::memcpy(xyz, rec + 12 * k, 12);
      const Eigen::Vector3d v(xyz[0], xyz[1], xyz[2]);
      if (!v.allFinite()) {
        throw InputError(path, 0, "",
                         "triangle " + std::to_string(t) + " has a non-finite vertex (NaN or inf)");
      }
      face[k] = static_cast<int>(mesh.vertices.size());
      mesh.vertices.push_back(v);
    }
    mesh.faces.push_back(face);
    CheckVertexCount(mesh, path, 0);
  }
  return mesh;
}

// Three coordinates, all finite, from the rest of a line.
bool ReadPoint(std::istringstream& ls, Eigen::Vector3d* v) {
  return static_cast<bool>(ls >> v->x() >> v->y() >> v->z()) && v->allFinite();
}

TriangleMesh ParseAsciiStl(const std::string& data, const std::string& path) {
  TriangleMesh mesh;
  std::istringstream in(data);
  std::string line;
  int line_no = 0;
  std::vector<int> pending;
  bool ended = false;
  while (std::getline(in, line)) {
    ++line_no;
    std::istringstream ls(line);
    std::string word;
    ls >> word;
    if (word == "vertex") {
      Eigen::Vector3d v;
      if (!ReadPoint(ls, &v))
        throw InputError(path, line_no, "", "expected 'vertex x y z' with finite numbers");
      if (pending.size() == 3)
        throw InputError(path, line_no, "", "a facet must have exactly 3 vertices");
      pending.push_back(static_cast<int>(mesh.vertices.size()));
      mesh.vertices.push_back(v);
      CheckVertexCount(mesh, path, line_no);
    } else if (word == "endloop") {
      if (pending.size() != 3) {
        throw InputError(path, line_no, "", "a facet must have exactly 3 vertices");
      }
      mesh.faces.push_back({pending[0], pending[1], pending[2]});
      pending.clear();
    } else if (word == "endsolid") {
      ended = true;
    }
  }
  if (!pending.empty() || !ended) {
    throw InputError(path, line_no, "", "ASCII STL is truncated: it ends before 'endsolid'");
  }
  return mesh;
}

// One OBJ index: 1-based, or negative counting back from the last vertex.
int ObjIndex(const std::string& token, int vertex_count, const std::string& path, int line_no) {
  const std::string first = token.substr(0, token.find('/'));
  int index = 0;
  try {
    size_t used = 0;
    index = std::stoi(first, &used);
    if (used != first.size()) throw std::invalid_argument(first);
  } catch (const std::exception&) {
    throw InputError(path, line_no, "", "bad face index '" + Excerpt(token) + "'");
  }
  const int zero_based = index > 0 ? index - 1 : vertex_count + index;
  if (index == 0 || zero_based < 0 || zero_based >= vertex_count) {
    throw InputError(path, line_no, "",
                     "face index " + std::to_string(index) + " refers to no vertex (the file has " +
                         std::to_string(vertex_count) + " so far)");
  }
  return zero_based;
}

TriangleMesh ParseObj(const std::string& data, const std::string& path) {
  TriangleMesh mesh;
  std::istringstream in(data);
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    std::istringstream ls(line);
    std::string word;
    ls >> word;
    if (word == "v") {
      Eigen::Vector3d v;
      if (!ReadPoint(ls, &v))
        throw InputError(path, line_no, "", "expected 'v x y z' with finite numbers");
      mesh.vertices.push_back(v);
      CheckVertexCount(mesh, path, line_no);
    } else if (word == "f") {
      std::vector<int> polygon;
      std::string token;
      const int n = static_cast<int>(mesh.vertices.size());
      while (ls >> token) polygon.push_back(ObjIndex(token, n, path, line_no));
      if (polygon.size() < 3)
        throw InputError(path, line_no, "", "a face needs 3 or more vertices");
      for (size_t k = 1; k + 1 < polygon.size(); ++k) {
        mesh.faces.push_back({polygon[0], polygon[k], polygon[k + 1]});
      }
    }
  }
  return mesh;
}

}  // namespace

Eigen::Vector3d TriangleMesh::Min() const {
  if (vertices.empty()) return Eigen::Vector3d::Zero();
  Eigen::Vector3d m = vertices[0];
  for (const auto& v : vertices) m = m.cwiseMin(v);
  return m;
}

Eigen::Vector3d TriangleMesh::Max() const {
  if (vertices.empty()) return Eigen::Vector3d::Zero();
  Eigen::Vector3d m = vertices[0];
  for (const auto& v : vertices) m = m.cwiseMax(v);
  return m;
}

double TriangleMesh::Volume() const {
  double six_v = 0;
  for (const auto& f : faces) {
    six_v += vertices[f[0]].dot(vertices[f[1]].cross(vertices[f[2]]));
  }
  return six_v / 6.0;
}

double TriangleMesh::Area() const {
  double twice = 0;
  for (const auto& f : faces) {
    twice += (vertices[f[1]] - vertices[f[0]]).cross(vertices[f[2]] - vertices[f[0]]).norm();
  }
  return twice / 2.0;
}

TriangleMesh ParseMesh(const std::string& data, const std::string& name, double scale) {
  const std::string lower = Lower(name);
  TriangleMesh mesh;
  if (EndsWith(lower, ".stl")) {
    // ASCII files start with "solid" but so do some binary ones: trust the size first, and
    // text holds no NUL byte
    bool binary = data.size() >= 84;
    if (binary) {
      uint32_t count = 0;
      std::memcpy(&count, data.data() + 80, 4);
      binary = data.size() == 84 + 50ull * count || data.compare(0, 5, "solid") != 0 ||
               std::memchr(data.data(), '\0', data.size()) != nullptr;
    }
    if (!binary && data.compare(0, 5, "solid") != 0) {
      throw InputError(name, 0, "",
                       "not an STL file: " + std::to_string(data.size()) +
                           " bytes, too short for a binary STL and not starting with 'solid'");
    }
    mesh = binary ? ParseBinaryStl(data, name) : ParseAsciiStl(data, name);
  } else if (EndsWith(lower, ".obj")) {
    mesh = ParseObj(data, name);
  } else {
    throw InputError(name, 0, "", "unknown mesh format (use .stl or .obj)");
  }
  if (mesh.faces.empty()) throw InputError(name, 0, "", "the mesh holds no triangle");
  if (!std::isfinite(scale) || scale <= 0)
    throw InputError(name, 0, "", "the mesh scale must be a positive number");
  for (auto& v : mesh.vertices) {
    v *= scale;
    if (!v.allFinite())
      throw InputError(name, 0, "", "a coordinate times the scale is not a finite number");
  }
  return mesh;
}

TriangleMesh LoadMesh(const std::string& path, double scale) {
  const std::string lower = Lower(path);
  if (!EndsWith(lower, ".stl") && !EndsWith(lower, ".obj")) {
    throw InputError(path, 0, "", "unknown mesh format (use .stl or .obj)");
  }
  return ParseMesh(ReadRegularFile(path), path, scale);
}

void SaveObj(const TriangleMesh& mesh, const std::string& path) {
  std::ostringstream out;
  out.precision(9);
  for (const auto& v : mesh.vertices) out << "v " << v.x() << " " << v.y() << " " << v.z() << "\n";
  for (const auto& f : mesh.faces)
    out << "f " << f[0] + 1 << " " << f[1] + 1 << " " << f[2] + 1 << "\n";
  WriteOutputFile(path, out.str());
}

TriangleMesh CylinderMesh(double radius, double length, int segments) {
  TriangleMesh m;
  const double h = 0.5 * length;
  m.vertices.push_back({0, 0, -h});
  m.vertices.push_back({0, 0, h});
  for (int i = 0; i < segments; ++i) {
    const double a = 2 * kPi * i / segments;
    m.vertices.push_back({radius * std::cos(a), radius * std::sin(a), -h});
    m.vertices.push_back({radius * std::cos(a), radius * std::sin(a), h});
  }
  for (int i = 0; i < segments; ++i) {
    const int b0 = 2 + 2 * i, t0 = b0 + 1, b1 = 2 + 2 * ((i + 1) % segments), t1 = b1 + 1;
    m.faces.push_back({0, b1, b0});  // bottom cap, facing -z
    m.faces.push_back({1, t0, t1});  // top cap
    m.faces.push_back({b0, b1, t1});
    m.faces.push_back({b0, t1, t0});
  }
  return m;
}

}  // namespace traytwin

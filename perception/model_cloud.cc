#include "perception/model_cloud.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "common/errors.h"
#include "common/rng.h"

namespace traytwin::perception {
namespace {
constexpr double kTwoPi = 6.283185307179586476925286766559;
}

ModelCloud SampleCylinder(double radius, double length, int count, uint64_t seed) {
  TT_DEMAND(radius > 0 && length > 0 && count > 0);
  Rng rng(seed);
  const double side = kTwoPi * radius * length, cap = M_PI * radius * radius;
  ModelCloud m;
  m.points.reserve(count);
  m.normals.reserve(count);
  m.bend.reserve(count);
  for (int i = 0; i < count; ++i) {
    const double u = rng.Uniform() * (side + 2 * cap);
    const double a = rng.Uniform(0, kTwoPi);
    if (u < side) {
      const double z = rng.Uniform(-0.5 * length, 0.5 * length);
      m.points.emplace_back(radius * std::cos(a), radius * std::sin(a), z);
      m.normals.emplace_back(std::cos(a), std::sin(a), 0);
      m.bend.emplace_back(-std::sin(a) / radius, std::cos(a) / radius, 0);
    } else {
      const double top = u < side + cap ? 1.0 : -1.0;
      const double r = radius * std::sqrt(rng.Uniform());  // uniform over the disc
      m.points.emplace_back(r * std::cos(a), r * std::sin(a), 0.5 * length * top);
      m.normals.emplace_back(0, 0, top);
      m.bend.emplace_back(0, 0, 0);
    }
  }
  return m;
}

ModelCloud SampleMesh(const TriangleMesh& mesh, int count, uint64_t seed) {
  TT_DEMAND(!mesh.faces.empty() && count > 0);
  std::vector<double> cumulative;
  cumulative.reserve(mesh.faces.size());
  double total = 0;
  for (const auto& f : mesh.faces) {
    total += 0.5 * (mesh.vertices[f[1]] - mesh.vertices[f[0]])
                       .cross(mesh.vertices[f[2]] - mesh.vertices[f[0]])
                       .norm();
    cumulative.push_back(total);
  }
  Rng rng(seed);
  ModelCloud m;
  m.points.reserve(count);
  m.normals.reserve(count);
  for (int i = 0; i < count; ++i) {
    const double pick = rng.Uniform() * total;
    const size_t k = std::min(
        cumulative.size() - 1,
        size_t(std::lower_bound(cumulative.begin(), cumulative.end(), pick) - cumulative.begin()));
    const auto& f = mesh.faces[k];
    const Eigen::Vector3d &a = mesh.vertices[f[0]], &b = mesh.vertices[f[1]],
                          &c = mesh.vertices[f[2]];
    double s = rng.Uniform(), t = rng.Uniform();
    if (s + t > 1) {
      s = 1 - s;
      t = 1 - t;
    }
    m.points.push_back(a + s * (b - a) + t * (c - a));
    const Eigen::Vector3d n = (b - a).cross(c - a);
    m.normals.push_back(n.norm() > 0 ? n.normalized() : Eigen::Vector3d::UnitZ());
  }
  return m;
}

}  // namespace traytwin::perception

#include "sim/pad_contact.h"

#include <Eigen/Core>
#include <cmath>
#include <mutex>

#include "common/units.h"

namespace traytwin::sim {
namespace {

mjfCollision g_mujoco_cylinder_box = nullptr;
int g_pad_group = -1;

// The side must lie within this angle of the face for a line contact.
const double kMaxAxisToFace = std::sin(10.0 * kPi / 180.0);

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>;

}  // namespace

int PadCylinderContact(const mjModel* m, const mjData* d, mjContact* con, int g1, int g2,
                       mjtNum margin) {
  // MuJoCo orders a pair by geom type: g1 is the cylinder, g2 the box
  if (m->geom_group[g2] != g_pad_group) return g_mujoco_cylinder_box(m, d, con, g1, g2, margin);
  const Vec3 p = Eigen::Map<const Vec3>(d->geom_xpos + 3 * g1);
  const Vec3 a = Eigen::Map<const Mat3>(d->geom_xmat + 9 * g1).col(2);
  const double r = m->geom_size[3 * g1], L = m->geom_size[3 * g1 + 1];
  const Vec3 c = Eigen::Map<const Vec3>(d->geom_xpos + 3 * g2);
  const Mat3 R = Eigen::Map<const Mat3>(d->geom_xmat + 9 * g2);
  const Vec3 h = Eigen::Map<const Vec3>(m->geom_size + 3 * g2);

  // the box face whose normal separates best (separating-axis test over the face normals)
  double best = -INFINITY;
  int face = -1;
  double sign = 1;
  for (int k = 0; k < 3; ++k) {
    const Vec3 e = R.col(k);
    const double an = std::fabs(a.dot(e));
    const double extent = L * an + r * std::sqrt(std::max(0.0, 1 - an * an));
    for (double s : {1.0, -1.0}) {
      const double sep = s * e.dot(p - c) - h[k] - extent;
      if (sep > best) {
        best = sep;
        face = k;
        sign = s;
      }
    }
  }
  if (best > margin) return 0;
  const Vec3 n = sign * R.col(face);  // out of the box, toward the cylinder
  const double an = a.dot(n);
  if (std::fabs(an) > kMaxAxisToFace) return g_mujoco_cylinder_box(m, d, con, g1, g2, margin);

  // the side line nearest the face, q(t) = p + t a - r u, clipped to the face's rectangle
  const Vec3 u = (n - an * a).normalized();
  const Vec3 q0 = p - r * u;
  double t0 = -L, t1 = L;
  for (int j = 0; j < 3; ++j) {
    if (j == face) continue;
    const Vec3 e = R.col(j);
    const double f0 = e.dot(q0 - c), slope = e.dot(a);
    if (std::fabs(slope) < 1e-12) {
      if (std::fabs(f0) > h[j]) return g_mujoco_cylinder_box(m, d, con, g1, g2, margin);
      continue;
    }
    double lo = (-h[j] - f0) / slope, hi = (h[j] - f0) / slope;
    if (lo > hi) std::swap(lo, hi);
    t0 = std::max(t0, lo);
    t1 = std::min(t1, hi);
  }
  if (t0 > t1) return g_mujoco_cylinder_box(m, d, con, g1, g2, margin);

  int count = 0;
  for (double t : {t0, t1}) {
    if (count == 1 && t1 - t0 < 1e-6) break;
    const Vec3 q = q0 + t * a;
    const double dist = n.dot(q - c) - h[face];
    if (dist > margin) continue;
    mjContact& k = con[count++];
    k.dist = dist;
    for (int i = 0; i < 3; ++i) {
      k.pos[i] = q[i] - 0.5 * dist * n[i];
      k.frame[i] = -n[i];  // from geom1 (cylinder) to geom2 (box)
      k.frame[3 + i] = 0;
    }
  }
  return count;
}

void InstallPadCylinderContact(int pad_group) {
  static std::once_flag once;
  std::call_once(once, [pad_group] {
    g_pad_group = pad_group;
    g_mujoco_cylinder_box = mjCOLLISIONFUNC[mjGEOM_CYLINDER][mjGEOM_BOX];
    mjCOLLISIONFUNC[mjGEOM_CYLINDER][mjGEOM_BOX] = PadCylinderContact;
  });
}

}  // namespace traytwin::sim

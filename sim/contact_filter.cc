#include "sim/contact_filter.h"

#include <cmath>
#include <mutex>

namespace traytwin::sim {
namespace {

struct Axis {
  double x, y, z;
};

double Dot(const double* a, const Axis& n) { return a[0] * n.x + a[1] * n.y + a[2] * n.z; }
double Dot(const Axis& a, const Axis& n) { return a.x * n.x + a.y * n.y + a.z * n.z; }

// Column k of a row-major 3x3 rotation: the geom's local axis k in the world.
Axis Column(const mjtNum* R, int k) { return {R[k], R[3 + k], R[6 + k]}; }

// Half-width of geom g's extent along unit axis n (world); -1 when the type is not handled.
double HalfExtent(const mjModel* m, const mjData* d, int g, const Axis& n) {
  const mjtNum* R = d->geom_xmat + 9 * g;
  const mjtNum* s = m->geom_size + 3 * g;
  switch (m->geom_type[g]) {
    case mjGEOM_SPHERE:
      return s[0];
    case mjGEOM_CAPSULE: {
      const double c = std::fabs(Dot(Column(R, 2), n));
      return s[1] * c + s[0];
    }
    case mjGEOM_CYLINDER: {
      const double c = std::fabs(Dot(Column(R, 2), n));
      return s[1] * c + s[0] * std::sqrt(std::fmax(0.0, 1.0 - c * c));
    }
    case mjGEOM_BOX: {
      double h = 0;
      for (int k = 0; k < 3; ++k) h += s[k] * std::fabs(Dot(Column(R, k), n));
      return h;
    }
    case mjGEOM_MESH: {
      const int mesh = m->geom_dataid[g];
      const float* v = m->mesh_vert + 3 * m->mesh_vertadr[mesh];
      const int count = m->mesh_vertnum[mesh];
      // the axis in the geom frame
      const double lx = R[0] * n.x + R[3] * n.y + R[6] * n.z;
      const double ly = R[1] * n.x + R[4] * n.y + R[7] * n.z;
      const double lz = R[2] * n.x + R[5] * n.y + R[8] * n.z;
      double h = 0;
      for (int i = 0; i < count; ++i) {
        h = std::fmax(h, std::fabs(lx * v[3 * i] + ly * v[3 * i + 1] + lz * v[3 * i + 2]));
      }
      return h;
    }
    default:
      return -1;
  }
}

// MuJoCo's default filtering, which a contact-filter callback replaces.
bool DefaultRejects(const mjModel* m, int g1, int g2) {
  const int b1 = m->geom_bodyid[g1], b2 = m->geom_bodyid[g2];
  const int w1 = m->body_weldid[b1], w2 = m->body_weldid[b2];
  if (w1 == w2) return true;
  const bool bits = (m->geom_contype[g1] & m->geom_conaffinity[g2]) ||
                    (m->geom_contype[g2] & m->geom_conaffinity[g1]);
  if (!bits) return true;
  if (!(m->opt.disableflags & mjDSBL_FILTERPARENT) && w1 != 0 && w2 != 0) {
    const int p1 = m->body_weldid[m->body_parentid[w1]];
    const int p2 = m->body_weldid[m->body_parentid[w2]];
    if (p1 == w2 || p2 == w1) return true;
  }
  return false;
}

bool Separated(const mjModel* m, const mjData* d, int g1, int g2, const Axis& n, double margin) {
  const double h1 = HalfExtent(m, d, g1, n), h2 = HalfExtent(m, d, g2, n);
  if (h1 < 0 || h2 < 0) return false;
  const double gap =
      std::fabs(Dot(d->geom_xpos + 3 * g1, n) - Dot(d->geom_xpos + 3 * g2, n)) - h1 - h2;
  return gap > margin;
}

// Axes worth testing for geom g: a box's face normals, the axis of a cylinder or capsule.
int CandidateAxes(const mjModel* m, const mjData* d, int g, Axis* out) {
  const mjtNum* R = d->geom_xmat + 9 * g;
  switch (m->geom_type[g]) {
    case mjGEOM_BOX:
      for (int k = 0; k < 3; ++k) out[k] = Column(R, k);
      return 3;
    case mjGEOM_CYLINDER:
    case mjGEOM_CAPSULE:
      out[0] = Column(R, 2);
      return 1;
    default:
      return 0;
  }
}

}  // namespace

int TrayContactFilter(const mjModel* m, mjData* d, int g1, int g2) {
  if (DefaultRejects(m, g1, g2)) return 1;
  const double margin = std::fmax(m->geom_margin[g1], m->geom_margin[g2]);
  // MuJoCo's bounding-sphere test comes after this callback; doing it first spares the axes
  // of most pairs
  {
    const mjtNum* a = d->geom_xpos + 3 * g1;
    const mjtNum* b = d->geom_xpos + 3 * g2;
    const double reach = m->geom_rbound[g1] + m->geom_rbound[g2] + margin;
    const double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
    if (m->geom_rbound[g1] > 0 && m->geom_rbound[g2] > 0 &&
        dx * dx + dy * dy + dz * dz > reach * reach) {
      return 1;
    }
  }
  Axis axes[16];
  const int count1 = CandidateAxes(m, d, g1, axes);
  const int count2 = CandidateAxes(m, d, g2, axes + count1);
  int count = count1 + count2;
  // the line between the centres separates neighbouring parts
  const mjtNum* p1 = d->geom_xpos + 3 * g1;
  const mjtNum* p2 = d->geom_xpos + 3 * g2;
  const Axis dp{p2[0] - p1[0], p2[1] - p1[1], p2[2] - p1[2]};
  const double len = std::sqrt(Dot(dp, dp));
  if (len > 0) axes[count++] = {dp.x / len, dp.y / len, dp.z / len};
  // edge-edge directions: a box edge across a cylinder's axis (a part leaning over a rim)
  for (int i = 0; i < count1; ++i) {
    for (int j = count1; j < count1 + count2; ++j) {
      const Axis& a = axes[i];
      const Axis& b = axes[j];
      const Axis c{a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
      const double n = std::sqrt(Dot(c, c));
      if (n > 1e-6 && count < 16) axes[count++] = {c.x / n, c.y / n, c.z / n};
    }
  }
  for (int i = 0; i < count; ++i) {
    if (Separated(m, d, g1, g2, axes[i], margin)) return 1;
  }
  return 0;
}

void InstallContactFilter() {
  static std::once_flag once;
  std::call_once(once, [] { mjcb_contactfilter = TrayContactFilter; });
}

}  // namespace traytwin::sim

#include "sim/plane_cylinder.h"

#include <cmath>
#include <mutex>

namespace traytwin::sim {
namespace {

void Set(mjContact* c, const mjtNum* p, const mjtNum* normal, mjtNum dist) {
  c->dist = dist;
  for (int i = 0; i < 3; ++i) {
    c->pos[i] = p[i] - 0.5 * dist * normal[i];
    c->frame[i] = normal[i];
    c->frame[3 + i] = 0;
  }
}

}  // namespace

int RobustPlaneCylinder(const mjModel* m, const mjData* d, mjContact* con, int g1, int g2,
                        mjtNum margin) {
  const mjtNum* pos1 = d->geom_xpos + 3 * g1;
  const mjtNum* mat1 = d->geom_xmat + 9 * g1;
  const mjtNum* pos2 = d->geom_xpos + 3 * g2;
  const mjtNum* mat2 = d->geom_xmat + 9 * g2;
  const mjtNum radius = m->geom_size[3 * g2], half = m->geom_size[3 * g2 + 1];
  const mjtNum normal[3] = {mat1[2], mat1[5], mat1[8]};
  mjtNum axis[3] = {mat2[2], mat2[5], mat2[8]};

  // axis toward the plane
  mjtNum prjaxis = normal[0] * axis[0] + normal[1] * axis[1] + normal[2] * axis[2];
  if (prjaxis > 0) {
    for (mjtNum& a : axis) a = -a;
    prjaxis = -prjaxis;
  }
  const mjtNum dist0 = (pos2[0] - pos1[0]) * normal[0] + (pos2[1] - pos1[1]) * normal[1] +
                       (pos2[2] - pos1[2]) * normal[2];

  // from the axis to the rim point nearest the plane: -normal without its axial part
  mjtNum vec[3];
  for (int i = 0; i < 3; ++i) vec[i] = axis[i] * prjaxis - normal[i];
  const mjtNum along = vec[0] * axis[0] + vec[1] * axis[1] + vec[2] * axis[2];
  for (int i = 0; i < 3; ++i) vec[i] -= along * axis[i];
  const mjtNum len = std::sqrt(vec[0] * vec[0] + vec[1] * vec[1] + vec[2] * vec[2]);
  if (len > 1e-9) {
    for (mjtNum& v : vec) v *= radius / len;
  } else {  // upright on the plane: any radial direction, the cylinder's x axis
    vec[0] = mat2[0] * radius;
    vec[1] = mat2[3] * radius;
    vec[2] = mat2[6] * radius;
  }
  const mjtNum prjvec = vec[0] * normal[0] + vec[1] * normal[1] + vec[2] * normal[2];
  for (mjtNum& a : axis) a *= half;
  prjaxis *= half;

  int count = 0;
  mjtNum p[3];
  // nearest rim point of the near cap
  const mjtNum d1 = dist0 + prjaxis + prjvec;
  if (d1 > margin) return 0;
  for (int i = 0; i < 3; ++i) p[i] = pos2[i] + vec[i] + axis[i];
  Set(con + count++, p, normal, d1);
  // nearest rim point of the far cap
  const mjtNum d2 = dist0 - prjaxis + prjvec;
  if (d2 <= margin) {
    for (int i = 0; i < 3; ++i) p[i] = pos2[i] + vec[i] - axis[i];
    Set(con + count++, p, normal, d2);
  }
  // two more points of the near cap, a triangle with the first
  const mjtNum d3 = dist0 + prjaxis - 0.5 * prjvec;
  if (d3 <= margin) {
    mjtNum side[3] = {vec[1] * axis[2] - vec[2] * axis[1], vec[2] * axis[0] - vec[0] * axis[2],
                      vec[0] * axis[1] - vec[1] * axis[0]};
    const mjtNum s = std::sqrt(side[0] * side[0] + side[1] * side[1] + side[2] * side[2]);
    for (mjtNum& v : side) v *= radius * std::sqrt(3.0) / 2 / s;
    for (int sign : {1, -1}) {
      for (int i = 0; i < 3; ++i) p[i] = pos2[i] + sign * side[i] + axis[i] - 0.5 * vec[i];
      Set(con + count++, p, normal, d3);
    }
  }
  return count;
}

void InstallRobustPlaneCylinder() {
  static std::once_flag once;
  std::call_once(once,
                 [] { mjCOLLISIONFUNC[mjGEOM_PLANE][mjGEOM_CYLINDER] = RobustPlaneCylinder; });
}

}  // namespace traytwin::sim

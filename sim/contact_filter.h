#pragma once
/// A midphase for MuJoCo 2.2.2, installed as its contact-filter callback.
///
/// MuJoCo 2.2.2 tests every geom pair whose bounding spheres overlap with the full convex
/// narrowphase (libccd for cylinder-box). A part in a hole overlaps the bounding spheres of all
/// its hole's wall segments, so most of the collision time went to pairs that cannot touch.
/// This filter first applies MuJoCo's own rules (contype/conaffinity, same weld, parent-child)
/// and then a conservative separating-axis test on the geoms' face normals and axes: a pair is
/// skipped only when the two shapes are provably apart by more than their contact margin, so the
/// contacts MuJoCo computes are unchanged.

#include <mujoco/mujoco.h>

namespace traytwin::sim {

/// Installs the filter for every model in the process (idempotent).
void InstallContactFilter();

/// The filter itself: 1 to skip the pair, 0 to collide.
int TrayContactFilter(const mjModel* m, mjData* d, int geom1, int geom2);

}  // namespace traytwin::sim

#pragma once
/// Line contacts between a cylinder's side and the face of a gripper pad, for MuJoCo 2.2.2's
/// collision table.
///
/// MuJoCo 2.2.2 collides cylinders with boxes through libccd, which returns one point of
/// what is really a line contact, even with multiccd: a part squeezed between two box pads
/// got its single contact at the top of one pad and the bottom of the other, alternating every
/// step, so it rocked and ratcheted out of the jaws. When the cylinder's side lies against a
/// pad's face (axis within 10 degrees of the face plane), this gives the two contacts at the
/// ends of the touching line, clipped to the face; any other configuration, and every box that
/// is not a pad, goes to MuJoCo's own function.

#include <mujoco/mujoco.h>

namespace traytwin::sim {

int PadCylinderContact(const mjModel* m, const mjData* d, mjContact* con, int g1, int g2,
                       mjtNum margin);

/// Puts PadCylinderContact into mjCOLLISIONFUNC (process-wide, idempotent). Boxes in geom
/// group `pad_group` are pads.
void InstallPadCylinderContact(int pad_group);

}  // namespace traytwin::sim

#pragma once
/// A numerically robust plane-cylinder contact for MuJoCo 2.2.2's collision table.
///
/// MuJoCo 2.2.2's mjc_PlaneCylinder finds the rim point nearest the plane from
/// (axis * (axis . n) - n), a vector that vanishes for an upright cylinder. It treats the
/// cylinder as upright only when that vector is shorter than 1e-15; an upright part whose
/// orientation carries rounding noise of that size gets a direction made of noise, the contact
/// test then looks 4 mm above the floor and returns nothing, and the part falls into the floor
/// and is thrown out of its hole. This version removes the axial component of the vector
/// before normalising it and treats anything within 1e-9 rad of upright as upright; otherwise
/// it produces the same contacts as MuJoCo's.

#include <mujoco/mujoco.h>

namespace traytwin::sim {

int RobustPlaneCylinder(const mjModel* m, const mjData* d, mjContact* con, int g1, int g2,
                        mjtNum margin);

/// Puts RobustPlaneCylinder into mjCOLLISIONFUNC (process-wide, idempotent).
void InstallRobustPlaneCylinder();

}  // namespace traytwin::sim

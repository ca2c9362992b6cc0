#pragma once
/// What perception needs of the cell before any frame is taken, checked against the scene
/// (part of ValidateScene): the camera must resolve the parts above the tray's noise, the
/// calibration errors must lie within the tray localisation's search, and the grasp options
/// must fit the part and the gripper. Each relation uses the thresholds perception itself
/// derives at every hole (perception/cell_thresholds.h), so a scene refused here is one whose
/// frames no setting of the pipeline's other options could read.

#include <optional>

#include "sim/cell_limits.h"
#include "sim/scene.h"
#include "sim/tilt_geometry.h"

namespace traytwin::sim {

/// The first of these relations `scene` breaks, or nothing.
std::optional<LimitViolation> CheckPerceptionLimits(const Scene& scene, const PartDims& part);

}  // namespace traytwin::sim

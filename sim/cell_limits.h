#pragma once
/// The limits within which the simulated cell is sound, each derived from the physics of
/// MuJoCo 2.2.2's soft contacts, the gripper or the solver's memory, and the check of a scene
/// against them (part of ValidateScene).
///
/// MuJoCo regularises every contact by the inverse inertia the contact sees (its diagonal
/// entry of J M^-1 J'), scaled by (1 - d)/d with d the contact's impedance (solimp). Where an
/// outside force presses two contacts against each other through a light body, as the pads
/// squeeze a part, that regularisation, not the body's stiffness, sets how far the pads sink
/// in: about F (1 - d) tc^2 / (2 m) a side for a force F, contact time constant tc and part mass
/// m (two line-contact points a pad; measured within 10 % for 0.5 to 3 g parts at 15 N). The
/// same holds for a part resting on its weight alone: g (1 - d)/d tc^2 for one contact.

#include <optional>
#include <string>

#include "sim/scene.h"
#include "sim/tilt_geometry.h"

namespace traytwin::sim {

/// The pads' contact impedance (MuJoCo solimp d0, dmax, width) and its mixing weight against
/// a part's (solmix), as sim/mjcf_builder.cc writes them.
inline constexpr double kPadImpedance[3] = {0.95, 0.99, 0.0005};
inline constexpr double kPadSolmix = 100;
/// MuJoCo's default geom impedance, which the parts and the tray keep.
inline constexpr double kDefaultImpedance[3] = {0.9, 0.95, 0.001};

/// The most a soft contact may let the pads or the floor sink into a part, as a share of its
/// radius: beyond it the simulated grasp no longer holds the part where its surface is.
inline constexpr double kMaxSinkOfRadius = 0.1;
/// A part must stand this far out of its hole for the pads to grip it.
inline constexpr double kMinGripLength = 3e-3;
/// Most holes a tray may have. MuJoCo 2.2.2 sizes its constraint buffers from the number of
/// contacts and holds a dense njmax x njmax matrix, so the memory of the tray's physics grows
/// with the square of the parts: 0.5 GB for 256 parts, 1.1 GB for 400, about 7 GB for 1024
/// (measured peak resident memory); 256 keeps a campaign of several workers within a
/// workstation's memory, and a step of 256 parts takes 16 ms on one core.
inline constexpr int kMaxHoles = 256;

/// How far the pads, squeezing with `force`, sink into each side of a part of `mass` kg.
double PadSink(double force, double timeconst, double mass);
/// How far a part resting on one contact sinks under its weight.
double RestingSink(double timeconst);
/// The heaviest part two pads of `friction` squeezing with `force` hold while lifting at
/// `lift_accel` (Coulomb: 2 mu F >= m (g + a)). A heavier part is not refused: the physics
/// lets it slip, and the pick's report says why (a weak gripper is a cell worth studying).
double HeaviestHeldMass(double force, double friction, double lift_accel);
/// The friction coefficient of a pad on a part: MuJoCo takes the larger of the two geoms'.
double GripFriction(const Scene& scene);

/// A limit a scene breaks: the key to blame and what is wrong, with the relation and what is
/// allowed.
struct LimitViolation {
  std::string key;
  std::string message;
};

/// The first limit of the simulated cell `scene` breaks (the part's dimensions `part`), or
/// nothing.
std::optional<LimitViolation> CheckCellLimits(const Scene& scene, const PartDims& part);

}  // namespace traytwin::sim

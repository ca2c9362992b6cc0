#include "sim/cell_limits.h"

#include <algorithm>
#include <cmath>

#include "common/yaml_fields.h"

namespace traytwin::sim {
namespace {

constexpr double kGravity = 9.81;

// the impedance of a pad on a part once the pads are pressed in past the impedance's width:
// MuJoCo mixes the two geoms' solimp by their solmix weights
double PadImpedance() {
  const double w = kPadSolmix / (kPadSolmix + 1);
  return w * kPadImpedance[1] + (1 - w) * kDefaultImpedance[1];
}

// three significant digits, for messages
std::string Num(double x) {
  if (x == 0 || !std::isfinite(x)) return yaml::FormatNumber(x);
  const double scale = std::pow(10.0, 2 - std::floor(std::log10(std::fabs(x))));
  return yaml::FormatNumber(std::round(x * scale) / scale);
}

LimitViolation Violation(std::string key, std::string message) {
  return {std::move(key), std::move(message)};
}

}  // namespace

double PadSink(double force, double timeconst, double mass) {
  return force * (1 - PadImpedance()) * timeconst * timeconst / (2 * mass);
}

double RestingSink(double timeconst) {
  const double d = kDefaultImpedance[0];
  return kGravity * (1 - d) / d * timeconst * timeconst;
}

double HeaviestHeldMass(double force, double friction, double lift_accel) {
  return 2 * friction * force / (kGravity + lift_accel);
}

double GripFriction(const Scene& scene) {
  return std::max(scene.gripper.friction, scene.part.friction);
}

namespace {

// The soft contacts must hold the part where its surface is: under its own weight, and in
// the pads' squeeze.
std::optional<LimitViolation> CheckSoftContacts(const Scene& s, const PartDims& part) {
  const double max_sink = kMaxSinkOfRadius * part.radius;
  const double tc = s.physics.contact_timeconst;
  const double resting = RestingSink(tc);
  if (resting > max_sink) {
    const double most = std::sqrt(max_sink / RestingSink(1.0));
    return Violation(
        "physics.contact_timeconst_ms",
        Num(tc * 1e3) + " ms lets a part sink " + Num(resting * 1e3) +
            " mm into what it rests on (g (1 - d)/d tc^2 with MuJoCo's impedance d = " +
            Num(kDefaultImpedance[0]) + "), over a tenth of its " + Num(part.radius * 1e3) +
            " mm radius; allowed <= " + Num(most * 1e3) + " ms");
  }
  const GripperConfig& g = s.gripper;
  const double mass = s.part.mass;
  const double sink = PadSink(g.force, tc, mass);
  if (sink > max_sink) {
    const double lightest = mass * sink / max_sink;
    const double strongest = g.force * max_sink / sink;
    const std::string why =
        " makes the pads sink " + Num(sink * 1e3) + " mm into each side of the part" +
        " (MuJoCo's soft contact yields F (1 - d) tc^2 / 2m under the squeeze), over a" +
        " tenth of its " + Num(part.radius * 1e3) + " mm radius; ";
    if (g.force != GripperConfig().force) {
      return Violation("gripper.force_n", Num(g.force) + " N on a " + Num(mass * 1e3) + " g part" +
                                              why + "allowed <= " + Num(strongest) + " N");
    }
    if (tc != PhysicsConfig().contact_timeconst) {
      return Violation("physics.contact_timeconst_ms",
                       Num(tc * 1e3) + " ms with a " + Num(mass * 1e3) + " g part" + why +
                           "allowed <= " + Num(tc * std::sqrt(max_sink / sink) * 1e3) + " ms");
    }
    return Violation("part.mass_g", Num(mass * 1e3) + " g squeezed with " + Num(g.force) + " N" +
                                        why + "allowed >= " + Num(lightest * 1e3) +
                                        " g (or lower gripper.force_n)");
  }
  return std::nullopt;
}

}  // namespace

std::optional<LimitViolation> CheckCellLimits(const Scene& s, const PartDims& part) {
  const TrayConfig& t = s.tray;
  if (t.rows * t.cols > kMaxHoles) {
    return Violation(
        "tray.rows",
        "a " + std::to_string(t.rows) + " x " + std::to_string(t.cols) + " tray has " +
            std::to_string(t.rows * t.cols) + " holes; at most " + std::to_string(kMaxHoles) +
            " (the physics' memory grows with the square of the parts: 0.5 GB at 256)");
  }

  if (std::optional<LimitViolation> v = CheckSoftContacts(s, part)) return v;

  const PhysicsConfig& p = s.physics;
  if (p.settle_hold > p.settle_max) {
    const std::string why = " s: settling ends before one window of settle_hold_s " +
                            Num(p.settle_hold) + " s could show the parts at rest; ";
    if (p.settle_max != PhysicsConfig().settle_max) {
      return Violation("physics.settle_max_s",
                       Num(p.settle_max) + why + "allowed >= " + Num(p.settle_hold));
    }
    return Violation("physics.settle_hold_s",
                     Num(p.settle_hold) + " s is longer than settle_max_s " + Num(p.settle_max) +
                         " s: no window of rest could ever be seen; allowed [0, " +
                         Num(p.settle_max) + "]");
  }

  // the pads must reach down the part far enough to grip it ...
  const double stands_out = part.length - t.hole_depth;
  const control::PickOptions& pick = s.pick;
  if (pick.floor_clearance > stands_out - kMinGripLength) {
    return Violation("pick.floor_clearance_mm",
                     Num(pick.floor_clearance * 1e3) +
                         " mm keeps the pads' bottom too high: the parts stand " +
                         Num(stands_out * 1e3) + " mm out of the tray and the pads need " +
                         Num(kMinGripLength * 1e3) + " mm of one to grip; allowed [0, " +
                         Num((stands_out - kMinGripLength) * 1e3) + "]");
  }
  // ... and the lift must raise it past the success margin, less what a held part may slide in
  // the pads (at most the length they grip)
  const double slide = std::min(pick.max_slip, kMinGripLength);
  const double lifted = stands_out + pick.travel_clearance - slide;
  if (pick.success_margin > lifted) {
    return Violation("pick.success_margin_mm",
                     Num(pick.success_margin * 1e3) +
                         " mm is more than the lift raises the part: its lowest point" +
                         " rises to " + Num((stands_out + pick.travel_clearance) * 1e3) +
                         " mm above the tray (the tops and travel_clearance_mm), less the " +
                         Num(slide * 1e3) + " mm it may slide in the pads; allowed [0, " +
                         Num(lifted * 1e3) + "]");
  }
  return std::nullopt;
}

}  // namespace traytwin::sim

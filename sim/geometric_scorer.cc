#include "sim/geometric_scorer.h"

#include <algorithm>
#include <cmath>

#include "common/errors.h"

namespace traytwin::sim {
namespace {

constexpr double kSlice = 2.5e-4;
// Neighbours within this many pitches can meet the jaws.
constexpr double kReachPitches = 2.5;
// Calibrated against the physics scorer (Scorers.GeometricAgreesWithPhysics... in
// tests/sim/grasp_test.cc). A pad whose
// edge clips the target's rim by less than this shoves it toward the middle of the jaws
// instead of landing on it ...
constexpr double kShove = 1.5e-4;
// ... and a part whose axis passes beside a pad face by less than this fraction of its radius
// is still held by the pad's edge; farther out the physics squeezes it out during the hold.
constexpr double kEdgeHold = 0.08;

using Vec2 = Eigen::Vector2d;

// Distance from point p to the convex polygon `poly` (counter-clockwise); 0 inside.
double DistanceToPolygon(const Vec2& p, const std::vector<Vec2>& poly) {
  bool inside = true;
  double best = INFINITY;
  const size_t n = poly.size();
  for (size_t i = 0; i < n; ++i) {
    const Vec2& a = poly[i];
    const Vec2& b = poly[(i + 1) % n];
    const Vec2 e = b - a;
    const double cross = e.x() * (p.y() - a.y()) - e.y() * (p.x() - a.x());
    if (cross < 0) inside = false;
    const double t = std::clamp((p - a).dot(e) / e.squaredNorm(), 0.0, 1.0);
    best = std::min(best, (a + t * e - p).norm());
  }
  return inside ? 0.0 : best;
}

// A part's horizontal cross-section at one height, in the tool frame's xy.
struct Section {
  bool exists = false;
  Vec2 centre = Vec2::Zero();
  Vec2 lean = Vec2::UnitX();  // unit, along the ellipse's long axis
  double stretch = 1;         // long semi-axis / radius = 1 / cos(tilt)
};

Section SectionAt(const Eigen::Isometry3d& X_tool_part, double z_tool, double half_length) {
  Section s;
  const Eigen::Vector3d c = X_tool_part.translation();
  const Eigen::Vector3d a = X_tool_part.linear().col(2);
  if (std::fabs(a.z()) < 0.2) return s;  // lying parts are not handled here
  const double t = (z_tool - c.z()) / a.z();
  if (std::fabs(t) > half_length) return s;
  s.exists = true;
  s.centre = (c + t * a).head<2>();
  const Vec2 h = a.head<2>();
  if (h.norm() > 1e-9) s.lean = h.normalized();
  s.stretch = 1 / std::fabs(a.z());
  return s;
}

// How deep the ellipse of `s` (radius r) reaches into the axis-aligned rectangle [lo, hi]
// (negative: the gap between them). In coordinates where the ellipse is a circle the
// rectangle is a parallelogram.
double Intrusion(const Section& s, double r, const Vec2& lo, const Vec2& hi) {
  const Vec2 perp(-s.lean.y(), s.lean.x());
  auto ToCircle = [&](const Vec2& p) {
    const Vec2 d = p - s.centre;
    return Vec2(d.dot(s.lean) / s.stretch, d.dot(perp));
  };
  // the map is a scaling along one axis in a rotated frame: the corners stay counter-clockwise
  const std::vector<Vec2> poly = {ToCircle(lo), ToCircle({hi.x(), lo.y()}), ToCircle(hi), ToCircle({lo.x(), hi.y()})};
  return r - DistanceToPolygon(Vec2::Zero(), poly);
}

}  // namespace

GeometricPick GeometricPickOf(const Cell& cell, const PickSimulator& picker, int k,
                              const control::PickPlan& plan) {
  const Scene& scene = cell.scene();
  const control::ScaraModel scara = ScaraModelOf(scene);
  GeometricPick g;
  const control::ToolPose tool = control::ForwardKinematics(scara, plan.grasp_q);
  g.X_W_tool = Eigen::Translation3d(tool.p_W) * Eigen::AngleAxisd(tool.yaw, Eigen::Vector3d::UnitZ());
  for (const auto& s : plan.segments) {
    if (s.name == "descend") g.descent = control::ForwardKinematics(scara, s.move.from).p_W.z() - tool.p_W.z();
  }
  g.tray_top_z = cell.layout().X_WT.translation().z();
  g.part = cell.layout().part;
  g.gripper = scene.gripper;
  g.hole_clearance = std::max(0.0, cell.layout().hole.radius - cell.layout().part.radius);
  g.X_W_target = cell.PartPose(k);
  for (int j = 0; j < cell.num_parts(); ++j) {
    if (j == k || picker.removed(j)) continue;
    const Eigen::Isometry3d X = cell.PartPose(j);
    if ((X.translation() - g.X_W_target.translation()).head<2>().norm() < kReachPitches * scene.tray.pitch) {
      g.X_W_neighbours.push_back(X);
    }
  }
  return g;
}

PickOutcome ScoreGeometric(const GeometricPick& pick) {
  PickOutcome out;
  const GripperConfig& g = pick.gripper;
  const double r = pick.part.radius, half = 0.5 * pick.part.length;
  const Eigen::Isometry3d X_tool_W = pick.X_W_tool.inverse();
  const double tool_z = pick.X_W_tool.translation().z();

  // the pads' footprints in the tool frame, open
  const double inner = 0.5 * g.opening, outer = inner + g.pad_thickness, w = 0.5 * g.pad_width;
  const Vec2 pad_lo[2] = {{-outer, -w}, {inner, -w}};
  const Vec2 pad_hi[2] = {{-inner, w}, {outer, w}};

  std::vector<Eigen::Isometry3d> parts{X_tool_W * pick.X_W_target};
  for (const auto& X : pick.X_W_neighbours) parts.push_back(X_tool_W * X);

  // the descent: the pads' bottom comes down from `descent` above the grasp to it, each pad
  // spanning pad_height above its bottom, so whatever a pad meets highest, it meets first. A
  // pad that clips the target between the jaws by less than kShove shoves it toward the
  // middle; anything deeper, or any touch of a neighbour, is a landing.
  const double top = pick.descent + g.pad_height;
  for (double z = top; z >= 0; z -= kSlice) {
    for (size_t k = 0; k < parts.size(); ++k) {
      const Section s = SectionAt(parts[k], z, half);
      if (!s.exists) continue;
      const bool between = k == 0 && std::fabs(s.centre.x()) < inner;
      const double allowed = between ? std::min(kShove, pick.hole_clearance) : 0.0;
      for (int p = 0; p < 2; ++p) {
        const double depth = Intrusion(s, r, pad_lo[p], pad_hi[p]);
        if (depth <= allowed) continue;
        out.failure = k == 0 ? PickFailure::kJawOnPart : PickFailure::kJawOnNeighbour;
        out.detail = std::string(p == 0 ? "the left" : "the right") + " pad meets " +
                     (k == 0 ? "the part" : "a neighbouring part") +
                     Format(" %.1f mm above the grasp height, %.1f mm deep", z * 1e3, depth * 1e3);
        return out;
      }
    }
  }
  if (tool_z < pick.tray_top_z - 1e-4) {
    out.failure = PickFailure::kJawOnTray;
    out.detail = Format("the pads would reach %.1f mm below the tray's top", (pick.tray_top_z - tool_z) * 1e3);
    return out;
  }

  // the grip: over the pads' height the section lies between the pads (checked above), and
  // the pads hold it where its axis passes in front of their faces
  const double hold_width = w + kEdgeHold * r;
  int touching = 0, held = 0, slices = 0;
  for (double z = 0; z <= g.pad_height + 1e-12; z += kSlice) {
    const Section s = SectionAt(parts[0], z, half);
    if (!s.exists) continue;
    ++slices;
    // how far the section reaches along y
    const double ry = r * std::hypot(s.stretch * s.lean.y(), s.lean.x());
    if (std::fabs(s.centre.x()) < inner && std::fabs(s.centre.y()) < w + ry) ++touching;
    if (std::fabs(s.centre.x()) < inner && std::fabs(s.centre.y()) <= hold_width) ++held;
  }
  if (touching == 0) {
    out.failure = PickFailure::kMissed;
    out.detail = "the part does not reach between the pads";
    return out;
  }
  if (2 * held < slices) {
    out.failure = PickFailure::kSlipped;
    out.detail = "the part's axis passes too far beside the pad faces: the jaws would squeeze it out sideways";
    return out;
  }
  out.success = true;
  return out;
}

}  // namespace traytwin::sim

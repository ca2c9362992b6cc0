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

// A part's horizontal cross-section at one height, in the tool frame's xy: the ellipse the
// plane cuts from the round side, clipped where it cuts the end faces. A leaning part's top
// face is tilted, so the part reaches r sin(tilt) higher than its axis's end on the high side
// and ends as much lower on the low side.
struct Section {
  bool exists = false;
  bool axis_inside = false;    // the axis crosses the plane between the end faces
  Vec2 centre = Vec2::Zero();  // where the axis crosses the plane
  Vec2 lean = Vec2::UnitX();   // unit, along the ellipse's long axis
  double stretch = 1;          // long semi-axis / radius = 1 / cos(tilt)
  std::vector<Vec2> outline;   // counter-clockwise
};

// The ellipse's outline is a polygon of this many sides, halfway between the inscribed and
// the circumscribed one: off the true outline by at most r (1 / cos(pi / n) - 1) / 2 (0.01 mm
// for a 5 mm radius).
constexpr int kOutlineSides = 32;
const double kOutlineScale = 0.5 * (1 + 1 / std::cos(M_PI / kOutlineSides));

// The part of the convex polygon `poly` where n . p <= d.
std::vector<Vec2> ClipHalfPlane(const std::vector<Vec2>& poly, const Vec2& n, double d) {
  std::vector<Vec2> out;
  const size_t m = poly.size();
  for (size_t i = 0; i < m; ++i) {
    const Vec2& a = poly[i];
    const Vec2& b = poly[(i + 1) % m];
    const double da = n.dot(a) - d, db = n.dot(b) - d;
    if (da <= 0) out.push_back(a);
    if ((da < 0) != (db < 0) && da != db) out.push_back(a + (b - a) * (da / (da - db)));
  }
  return out;
}

Section SectionAt(const Eigen::Isometry3d& X_tool_part, double z_tool, double radius,
                  double half_length) {
  Section s;
  const Eigen::Vector3d c = X_tool_part.translation();
  Eigen::Vector3d a = X_tool_part.linear().col(2);
  if (a.z() < 0) a = -a;      // the part is the same either way up
  if (a.z() < 0.2) return s;  // lying parts are not handled here
  const double t = (z_tool - c.z()) / a.z();
  s.stretch = 1 / a.z();
  // the plane meets the solid only where the axis crosses it within r tan(tilt) of an end face
  const double sin_tilt = a.head<2>().norm();
  if (std::fabs(t) > half_length + radius * sin_tilt * s.stretch + 1e-12) return s;
  s.axis_inside = std::fabs(t) <= half_length;
  s.centre = (c + t * a).head<2>();
  if (sin_tilt > 1e-9) s.lean = a.head<2>() / sin_tilt;
  const Vec2 across(-s.lean.y(), s.lean.x());
  // in the plane, u along the lean and v across it: the side is u^2 cos^2 + v^2 <= r^2, and the
  // axial coordinate is t + u sin(tilt), which the end faces bound by +-half_length
  static const std::vector<Vec2> kCircle = [] {
    const double scale = kOutlineScale;
    std::vector<Vec2> c;
    for (int i = 0; i < kOutlineSides; ++i) {
      const double phi = 2 * M_PI * i / kOutlineSides;
      c.emplace_back(scale * std::cos(phi), scale * std::sin(phi));
    }
    return c;
  }();
  std::vector<Vec2> uv;
  uv.reserve(kOutlineSides + 2);
  for (const Vec2& q : kCircle) uv.emplace_back(radius * s.stretch * q.x(), radius * q.y());
  if (sin_tilt > 1e-9) {
    uv = ClipHalfPlane(uv, Vec2::UnitX(), (half_length - t) / sin_tilt);
    uv = ClipHalfPlane(uv, -Vec2::UnitX(), (half_length + t) / sin_tilt);
  } else if (!s.axis_inside) {
    uv.clear();
  }
  if (uv.size() < 3) return s;
  s.exists = true;
  for (const Vec2& q : uv) s.outline.push_back(s.centre + q.x() * s.lean + q.y() * across);
  return s;
}

// How deep the section reaches into the axis-aligned rectangle [lo, hi]: the least overlap of
// their projections over the separating axes of two convex polygons (the rectangle's and the
// outline's edge normals), which is how far one must move to clear the other; negative: they
// are apart (by at least that much).
double Intrusion(const Section& s, const Vec2& lo, const Vec2& hi) {
  const std::vector<Vec2>& poly = s.outline;
  const Vec2 box[4] = {lo, {hi.x(), lo.y()}, hi, {lo.x(), hi.y()}};
  double depth = INFINITY;
  auto Axis = [&](const Vec2& n) {
    double p0 = INFINITY, p1 = -INFINITY, b0 = INFINITY, b1 = -INFINITY;
    for (const Vec2& q : poly) {
      p0 = std::min(p0, n.dot(q));
      p1 = std::max(p1, n.dot(q));
    }
    for (const Vec2& q : box) {
      b0 = std::min(b0, n.dot(q));
      b1 = std::max(b1, n.dot(q));
    }
    depth = std::min(depth, std::min(p1 - b0, b1 - p0));
  };
  Axis(Vec2::UnitX());
  Axis(Vec2::UnitY());
  for (size_t i = 0; i < poly.size(); ++i) {
    const Vec2 e = poly[(i + 1) % poly.size()] - poly[i];
    if (e.squaredNorm() > 1e-18) Axis(Vec2(-e.y(), e.x()).normalized());
  }
  return depth;
}

// Whether the section's outline can reach the rectangle at all (a cheap test first).
bool Near(const Section& s, double radius, const Vec2& lo, const Vec2& hi) {
  const double reach = kOutlineScale * radius * s.stretch;
  return s.centre.x() > lo.x() - reach && s.centre.x() < hi.x() + reach &&
         s.centre.y() > lo.y() - reach && s.centre.y() < hi.y() + reach;
}

}  // namespace

GeometricPick GeometricPickOf(const Cell& cell, const PickSimulator& picker, int k,
                              const control::PickPlan& plan) {
  const Scene& scene = cell.scene();
  const control::ScaraModel scara = ScaraModelOf(scene);
  GeometricPick g;
  const control::ToolPose tool = control::ForwardKinematics(scara, plan.grasp_q);
  g.X_W_tool =
      Eigen::Translation3d(tool.p_W) * Eigen::AngleAxisd(tool.yaw, Eigen::Vector3d::UnitZ());
  for (const auto& s : plan.segments) {
    if (s.name == "descend")
      g.descent = control::ForwardKinematics(scara, s.move.from).p_W.z() - tool.p_W.z();
  }
  g.tray_top_z = cell.layout().X_WT.translation().z();
  g.part = cell.layout().part;
  g.gripper = scene.gripper;
  g.hole_clearance = std::max(0.0, cell.layout().hole.radius - cell.layout().part.radius);
  g.X_W_target = cell.PartPose(k);
  for (int j = 0; j < cell.num_parts(); ++j) {
    if (j == k || picker.removed(j)) continue;
    const Eigen::Isometry3d X = cell.PartPose(j);
    if ((X.translation() - g.X_W_target.translation()).head<2>().norm() <
        kReachPitches * scene.tray.pitch) {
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
      const Section s = SectionAt(parts[k], z, r, half);
      if (!s.exists) continue;
      const bool between = k == 0 && std::fabs(s.centre.x()) < inner;
      const double allowed = between ? std::min(kShove, pick.hole_clearance) : 0.0;
      for (int p = 0; p < 2; ++p) {
        if (!Near(s, r, pad_lo[p], pad_hi[p])) continue;
        const double depth = Intrusion(s, pad_lo[p], pad_hi[p]);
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
    out.detail = Format("the pads would reach %.1f mm below the tray's top",
                        (pick.tray_top_z - tool_z) * 1e3);
    return out;
  }

  // the grip: over the pads' height the section lies between the pads (checked above), and
  // the pads hold it where its axis passes in front of their faces
  const double hold_width = w + kEdgeHold * r;
  int touching = 0, held = 0, slices = 0;
  for (double z = 0; z <= g.pad_height + 1e-12; z += kSlice) {
    const Section s = SectionAt(parts[0], z, r, half);
    if (!s.axis_inside) continue;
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
    out.detail =
        "the part's axis passes too far beside the pad faces: the jaws would squeeze it out "
        "sideways";
    return out;
  }
  out.success = true;
  return out;
}

}  // namespace traytwin::sim

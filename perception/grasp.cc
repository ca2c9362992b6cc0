#include "perception/grasp.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>

#include "common/errors.h"
#include "perception/cell_thresholds.h"

namespace traytwin::perception {
namespace {

using Vec2 = Eigen::Vector2d;

// The pads' swept volume is sampled along a neighbour's axis this finely.
constexpr double kAxisStep = 2.5e-4;
// Obstacles farther from every yaw's pads than this beyond what the nearest would need are left
// out: the clearance reported is then "none near".
constexpr double kNear = 0.010;

// The grasp on the axis `depth` below the top, closing along horizontal unit c.
Grasp GraspAlong(const Eigen::Isometry3d& X_WP, const PartDims& part, const GripperShape& gripper,
                 const Eigen::Vector3d& up_W, Eigen::Vector3d c, double depth) {
  Grasp g;
  const Eigen::Vector3d a = X_WP.linear().col(2);
  g.p_W = GraspPoint(X_WP, part, depth);
  g.depth_below_top = depth;
  c = (c - c.dot(up_W) * up_W).normalized();
  g.closing_W = c;
  g.yaw = std::atan2(c.y(), c.x());
  if (g.yaw >= M_PI / 2) g.yaw -= M_PI;
  if (g.yaw < -M_PI / 2) g.yaw += M_PI;
  // the part between the pads: its round section plus the run of the axis along the closing
  // direction over the pads' height
  const double ac = std::fabs(a.dot(c));
  const double az = std::max(1e-6, std::fabs(a.dot(up_W)));
  g.width = 2 * part.radius * std::sqrt(std::max(0.0, 1 - ac * ac)) + gripper.pad_height / az * ac;
  return g;
}

// PlanGrasp's rule: across the lean, so the jaws meet the round section at one height; upright
// parts along the tray's diagonal, where the neighbours are farthest.
Eigen::Vector3d RuleClosing(const Eigen::Isometry3d& X_WP, const Eigen::Vector3d& up_W,
                            const Eigen::Vector3d& tray_diagonal_W) {
  const Eigen::Vector3d a = X_WP.linear().col(2);
  const Eigen::Vector3d lean = a - a.dot(up_W) * up_W;
  return lean.norm() > std::sin(1.0 * M_PI / 180) ? up_W.cross(lean) : tray_diagonal_W;
}

// Signed distance from q to the rectangle [lo, hi]: negative inside, by the depth.
double RectangleDistance(const Vec2& q, const Vec2& lo, const Vec2& hi) {
  const double dx = std::max(lo.x() - q.x(), q.x() - hi.x());
  const double dy = std::max(lo.y() - q.y(), q.y() - hi.y());
  return std::hypot(std::max(dx, 0.0), std::max(dy, 0.0)) + std::min(std::max(dx, dy), 0.0);
}

// The grasp's frame: x the closing direction, y across it, z up, origin at the pads' bottom
// on the grasp axis; and the two pads' footprints in its xy.
struct PadFrame {
  Eigen::Vector3d origin, x, y, z;
  Vec2 lo[2], hi[2];

  PadFrame(const Grasp& g, const GripperShape& gripper, const Eigen::Vector3d& up_W) {
    z = up_W.normalized();
    x = (g.closing_W - g.closing_W.dot(z) * z).normalized();
    y = z.cross(x);
    origin = g.p_W - 0.5 * gripper.pad_height * z;
    const double inner = 0.5 * gripper.opening, outer = inner + gripper.pad_thickness;
    const double w = 0.5 * gripper.pad_width;
    lo[0] = {-outer, -w};
    hi[0] = {-inner, w};
    lo[1] = {inner, -w};
    hi[1] = {outer, w};
  }
  Eigen::Vector3d Local(const Eigen::Vector3d& p_W) const {
    const Eigen::Vector3d d = p_W - origin;
    return {d.dot(x), d.dot(y), d.dot(z)};
  }
  // Distance of a local point from the pads swept over every height above their bottom.
  double Distance(const Eigen::Vector3d& q) const {
    double best = INFINITY;
    for (int p = 0; p < 2; ++p) {
      const double across = RectangleDistance(q.head<2>(), lo[p], hi[p]);
      best = std::min(best, q.z() >= 0 ? across : std::hypot(std::max(across, 0.0), q.z()));
    }
    return best;
  }
};

// What the pads must keep from an obstacle: three standard deviations of both positions
// across the vertical, and the landing tolerance.
double PadNeed(double sigma, double obstacle_sigma) {
  return kNoiseSigmas * std::hypot(sigma, obstacle_sigma) + kPadLandingTolerance;
}

// One candidate grasp and how much room it leaves.
struct Candidate {
  Grasp grasp;
  double jaw_slack = 0, jaw_need = 0;
  double pad_slack = INFINITY, clearance = INFINITY, clearance_needed = 0;
  double Slack() const { return std::min(jaw_slack, pad_slack); }
  bool Clear() const { return grasp.fits && pad_slack >= 0; }
};

// The candidates of one part at one height.
struct Search {
  const Eigen::Isometry3d& X_WP;
  const PartDims& part;
  const GripperShape& gripper;
  const Eigen::Vector3d& up_W;
  const JawNeed& jaw_need;
  const GraspObstacles& obstacles;
  bool check;  // against the obstacles

  // Every closing direction at `depth` below the top, the grasp point's standard deviation
  // across the vertical `sigma`; `reach_out`: how far from the grasp axis obstacles were
  // looked for.
  std::vector<Candidate> At(double depth, double sigma,
                            const std::vector<Eigen::Vector3d>& directions,
                            double* reach_out) const {
    double widest = obstacles.point_sigma;
    for (const GraspObstacles::Part& n : obstacles.parts) widest = std::max(widest, n.sigma);
    // the obstacles near enough to matter: within kNear, beyond what the most uncertain of
    // them would need, of the circle the pads' outer corners turn on about the grasp axis
    *reach_out = ObstacleReach(gripper, sigma, widest);
    const Eigen::Vector3d g_W = GraspPoint(X_WP, part, depth);
    auto Across = [&](const Eigen::Vector3d& p) {
      const Eigen::Vector3d d = p - g_W;
      return (d - d.dot(up_W) * up_W).norm();
    };
    std::vector<const GraspObstacles::Part*> parts;
    std::vector<const Eigen::Vector3d*> points;
    if (check) {
      for (size_t i = 0; i < obstacles.parts.size(); ++i) {
        if (static_cast<int>(i) == obstacles.self) continue;
        const GraspObstacles::Part& n = obstacles.parts[i];
        // no point of a straight axis lies nearer than its middle less half its length
        const double d = Across(0.5 * (n.bottom_W + n.top_W)) - 0.5 * (n.top_W - n.bottom_W).norm();
        if (d - n.radius < *reach_out) parts.push_back(&n);
      }
      for (const Eigen::Vector3d& p : obstacles.points_W) {
        if (Across(p) < *reach_out) points.push_back(&p);
      }
    }
    std::vector<Candidate> all;
    for (const Eigen::Vector3d& c : directions) {
      Candidate k;
      k.grasp = GraspAlong(X_WP, part, gripper, up_W, c, depth);
      k.jaw_need = jaw_need(k.grasp.p_W, k.grasp.closing_W);
      CheckOpening(gripper, k.jaw_need, &k.grasp);
      k.jaw_slack = 0.5 * (gripper.opening - k.grasp.width) - k.jaw_need;
      auto Consider = [&](double clearance, double obstacle_sigma) {
        const double need = PadNeed(sigma, obstacle_sigma);
        if (clearance - need < k.pad_slack) {
          k.pad_slack = clearance - need;
          k.clearance = clearance;
          k.clearance_needed = need;
        }
      };
      for (const GraspObstacles::Part* n : parts) {
        Consider(PadClearance(k.grasp, gripper, up_W, n->bottom_W, n->top_W, n->radius), n->sigma);
      }
      for (const Eigen::Vector3d* p : points)
        Consider(PadClearance(k.grasp, gripper, up_W, *p), obstacles.point_sigma);
      all.push_back(k);
    }
    return all;
  }
};

}  // namespace

Eigen::Vector3d GraspPoint(const Eigen::Isometry3d& X_WP, const PartDims& part,
                           double depth_below_top) {
  return X_WP * Eigen::Vector3d(0, 0, 0.5 * part.length - depth_below_top);
}

Eigen::Vector3d GraspPoint(const Eigen::Isometry3d& X_WP, const PartDims& part,
                           const GraspOptions& options) {
  return GraspPoint(X_WP, part, options.depth_below_top);
}

std::vector<double> GraspDepths(const GraspOptions& options) {
  TT_DEMAND(options.height_candidates >= 1);
  const double deepest = options.depth_below_top;
  const double highest = std::min(options.min_depth_below_top, deepest);
  // one height where the range is none
  const int last = highest < deepest ? options.height_candidates - 1 : 0;
  std::vector<double> depths{deepest};
  for (int k = 1; k <= last; ++k)
    depths.push_back(k == last ? highest : deepest - (deepest - highest) * k / last);
  return depths;
}

double PadReach(const GripperShape& gripper) {
  return std::hypot(0.5 * gripper.opening + gripper.pad_thickness, 0.5 * gripper.pad_width);
}

double ObstacleReach(const GripperShape& gripper, double sigma, double widest_obstacle_sigma) {
  return PadReach(gripper) + PadNeed(sigma, widest_obstacle_sigma) + kNear;
}

Grasp PlanGrasp(const Eigen::Isometry3d& X_WP, const PartDims& part, const GripperShape& gripper,
                const Eigen::Vector3d& up_W, const Eigen::Vector3d& tray_diagonal_W,
                const GraspOptions& options, double clearance) {
  Grasp g = GraspAlong(X_WP, part, gripper, up_W, RuleClosing(X_WP, up_W, tray_diagonal_W),
                       options.depth_below_top);
  CheckOpening(gripper, clearance, &g);
  return g;
}

double PadClearance(const Grasp& g, const GripperShape& gripper, const Eigen::Vector3d& up_W,
                    const Eigen::Vector3d& p_W) {
  const PadFrame f(g, gripper, up_W);
  return f.Distance(f.Local(p_W));
}

double PadClearance(const Grasp& g, const GripperShape& gripper, const Eigen::Vector3d& up_W,
                    const Eigen::Vector3d& a_W, const Eigen::Vector3d& b_W, double r) {
  const PadFrame f(g, gripper, up_W);
  Eigen::Vector3d a = f.Local(a_W), b = f.Local(b_W);
  if (a.z() > b.z()) std::swap(a, b);
  // below the pads' bottom only the axis's highest point there can come nearest
  if (b.z() <= 0) return f.Distance(b) - r;
  if (a.z() < 0) a = a + (b - a) * (-a.z() / (b.z() - a.z()));
  const int steps = static_cast<int>(std::ceil((b - a).head<2>().norm() / kAxisStep));
  double best = INFINITY;
  for (int i = 0; i <= steps; ++i) {
    best = std::min(best, f.Distance(a + (b - a) * (steps ? double(i) / steps : 0.0)));
  }
  return best - r;
}

GraspChoice ChooseGrasp(const Eigen::Isometry3d& X_WP, const PartDims& part,
                        const GripperShape& gripper, const Eigen::Vector3d& up_W,
                        const Eigen::Vector3d& tray_diagonal_W, const GraspOptions& options,
                        const JawNeed& jaw_need, const GraspSigma& sigma,
                        const GraspObstacles& obstacles, const YawReach& reach) {
  TT_DEMAND(options.yaw_candidates >= 0 && options.height_candidates >= 1);
  std::vector<Eigen::Vector3d> directions{RuleClosing(X_WP, up_W, tray_diagonal_W)};
  // a horizontal basis of the tray: the half circle of closing directions
  Eigen::Vector3d e1 = tray_diagonal_W - tray_diagonal_W.dot(up_W) * up_W;
  e1.normalize();
  const Eigen::Vector3d e2 = up_W.cross(e1);
  for (int k = 0; k < options.yaw_candidates; ++k) {
    const double t = M_PI * k / options.yaw_candidates;
    directions.push_back(std::cos(t) * e1 + std::sin(t) * e2);
  }
  const bool check = options.yaw_candidates > 0;
  const Search search{X_WP, part, gripper, up_W, jaw_need, obstacles, check};

  GraspChoice out;
  Candidate best;  // of every height, the one with the most slack
  bool have_best = false;
  std::string unreachable;
  auto Take = [&](const Candidate& k) {
    out.grasp = k.grasp;
    out.clearance = k.clearance;
    out.clearance_needed = k.clearance_needed;
    out.jaw_clearance = k.jaw_need;
  };
  for (const double depth :
       check ? GraspDepths(options) : std::vector<double>{options.depth_below_top}) {
    ++out.heights;
    double reach_out = 0;
    const std::vector<Candidate> all =
        search.At(depth, sigma(GraspPoint(X_WP, part, depth)), directions, &reach_out);
    out.obstacle_reach = std::max(out.obstacle_reach, reach_out);
    // the most slack first; between equals, the most room from the obstacles
    std::vector<int> order(all.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int i, int j) {
      if (all[i].Slack() != all[j].Slack()) return all[i].Slack() > all[j].Slack();
      return all[i].pad_slack > all[j].pad_slack;
    });
    out.candidates += static_cast<int>(all.size());
    for (const Candidate& k : all) out.clear += k.Clear();
    if (!have_best || all[order.front()].Slack() > best.Slack()) best = all[order.front()];
    have_best = true;
    for (int i : order) {
      const Candidate& k = all[i];
      if (!k.Clear()) continue;
      const std::string why = reach ? reach(k.grasp.p_W, k.grasp.yaw) : std::string();
      if (!why.empty()) {
        if (unreachable.empty()) unreachable = why;
        continue;
      }
      Take(k);
      out.feasible = true;
      return out;
    }
  }
  Take(best);
  if (!unreachable.empty()) {
    out.reason = unreachable;
  } else if (!best.grasp.fits) {
    out.reason = best.grasp.reason;
  } else {
    out.reason = Format("of %.0f closing directions", static_cast<double>(directions.size())) +
                 (out.heights > 1 ? Format(" at %.0f heights", static_cast<double>(out.heights))
                                  : std::string()) +
                 ", none keeps the pads clear of the neighbours: the best passes " +
                 Format("%.2f mm from one", best.clearance * 1e3) +
                 Format(
                     ", %.2f mm needed (three standard deviations of both poses and the pads' "
                     "landing tolerance)",
                     best.clearance_needed * 1e3);
  }
  return out;
}

void CheckOpening(const GripperShape& gripper, double clearance, Grasp* g) {
  g->fits = g->width + 2 * clearance <= gripper.opening;
  g->reason.clear();
  if (g->fits) return;
  char buf[200];
  std::snprintf(
      buf, sizeof buf,
      "the part is %.1f mm across at the grasp; the %.1f mm opening leaves %.2f mm per jaw, "
      "less than the %.2f mm each needs",
      g->width * 1e3, gripper.opening * 1e3,
      std::max(0.0, 0.5 * (gripper.opening - g->width)) * 1e3, clearance * 1e3);
  g->reason = buf;
}

}  // namespace traytwin::perception

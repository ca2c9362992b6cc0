#include "perception/grasp.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace traytwin::perception {

Grasp PlanGrasp(const Eigen::Isometry3d& X_WP, const PartShape& part, const GripperShape& gripper,
                const Eigen::Vector3d& up_W, const Eigen::Vector3d& tray_diagonal_W,
                const GraspOptions& options, double clearance) {
  Grasp g;
  const Eigen::Vector3d a = X_WP.linear().col(2);
  g.p_W = X_WP * Eigen::Vector3d(0, 0, 0.5 * part.length - options.depth_below_top);
  // close across the lean, so the jaws meet the round section at one height; upright parts
  // along the tray's diagonal, where the neighbours are farthest
  const Eigen::Vector3d lean = a - a.dot(up_W) * up_W;
  Eigen::Vector3d c = lean.norm() > std::sin(1.0 * M_PI / 180) ? up_W.cross(lean) : tray_diagonal_W;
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
  CheckOpening(gripper, clearance, &g);
  return g;
}

void CheckOpening(const GripperShape& gripper, double clearance, Grasp* g) {
  g->fits = g->width + 2 * clearance <= gripper.opening;
  g->reason.clear();
  if (g->fits) return;
  char buf[200];
  std::snprintf(buf, sizeof buf,
                "the part is %.1f mm across at the grasp; the %.1f mm opening leaves %.2f mm per jaw, "
                "less than the %.2f mm each needs",
                g->width * 1e3, gripper.opening * 1e3, std::max(0.0, 0.5 * (gripper.opening - g->width)) * 1e3,
                clearance * 1e3);
  g->reason = buf;
}

}  // namespace traytwin::perception

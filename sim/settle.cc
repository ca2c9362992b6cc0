#include "sim/settle.h"

#include <chrono>
#include <cmath>
#include <cstdio>

#include "sim/mujoco_runtime.h"

namespace traytwin::sim {
namespace {

double LinearSpeed(const mjData* d, const PartJoint& j) {
  const mjtNum* v = d->qvel + j.qvel;
  return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

double AngularSpeed(const mjData* d, const PartJoint& j) {
  const mjtNum* w = d->qvel + j.qvel + 3;
  return std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
}

}  // namespace

PartSettle InspectPart(const mjData* d, const PartJoint& joint, const Layout& layout, int k) {
  const PartPlacement& p = layout.parts[k];
  const Eigen::Isometry3d X_HP =
      layout.holes[p.hole_index].X_WH.inverse() * BodyPose(d, joint.body);
  const Eigen::Vector3d bottom = X_HP * Eigen::Vector3d(0, 0, -0.5 * layout.part.length);
  PartSettle s;
  s.tilt = TiltOf(X_HP);
  s.speed = LinearSpeed(d, joint);
  s.angular_speed = AngularSpeed(d, joint);
  const double tol = 1e-3;
  s.in_hole = std::hypot(bottom.x(), bottom.y()) < layout.hole.radius + tol &&
              bottom.z() > -layout.hole.depth - tol && bottom.z() < 0 && X_HP.linear()(2, 2) > 0;
  return s;
}

SettleReport Settle(const mjModel* m, mjData* d, const std::vector<PartJoint>& joints,
                    const Layout& layout, const PhysicsConfig& physics) {
  InstallMujocoHandlers();
  const auto start = std::chrono::steady_clock::now();
  SettleReport report;
  const int n = static_cast<int>(joints.size());
  const double t0 = d->time;
  int warnings_before[mjNWARNING];
  for (int w = 0; w < mjNWARNING; ++w) warnings_before[w] = d->warning[w].number;

  // At rest means no net motion: over a window of settle_hold every part moves and turns
  // less than the thresholds allow. Contacts make instantaneous velocities jitter, so they
  // are a poor test; the mean velocity over the window is what an observer sees.
  const double window = std::max(physics.settle_hold, physics.timestep);
  std::vector<Eigen::Isometry3d> window_start(n);
  std::vector<bool> still(n, false);
  mj_forward(m, d);
  for (int k = 0; k < n; ++k) window_start[k] = BodyPose(d, joints[k].body);
  double window_t0 = 0;
  while (true) {
    mj_step(m, d);
    ++report.steps;
    const double t = d->time - t0;
    if (t - window_t0 + 1e-12 >= window) {
      bool all = true;
      for (int k = 0; k < n; ++k) {
        const Eigen::Isometry3d X = BodyPose(d, joints[k].body);
        const double moved = (X.translation() - window_start[k].translation()).norm();
        const double turned =
            Eigen::AngleAxisd(X.linear() * window_start[k].linear().transpose()).angle();
        still[k] = moved < physics.settle_speed * (t - window_t0) &&
                   turned < physics.settle_angular_speed * (t - window_t0);
        all = all && still[k];
        window_start[k] = X;
      }
      window_t0 = t;
      if (all) break;
    }
    if (t >= physics.settle_max) break;
  }
  mj_forward(m, d);
  report.sim_time = d->time - t0;
  report.all_at_rest = report.all_in_hole = true;
  for (int k = 0; k < n; ++k) {
    PartSettle s = InspectPart(d, joints[k], layout, k);
    s.at_rest = still[k];
    char buf[160];
    if (!s.in_hole) {
      s.problem = "left its hole";
    } else if (!s.at_rest) {
      std::snprintf(buf, sizeof buf, "still moving after %.2f s (%.2f mm/s, %.2f deg/s now)",
                    report.sim_time, s.speed * 1e3, s.angular_speed * 180 / M_PI);
      s.problem = buf;
    }
    report.all_at_rest = report.all_at_rest && s.at_rest;
    report.all_in_hole = report.all_in_hole && s.in_hole;
    report.parts.push_back(s);
  }
  report.warnings = TakeMujocoWarnings();
  // buffer overflows drop contacts silently in the physics: make them loud
  const char* names[] = {"contact buffer full (nconmax)", "constraint buffer full (njmax)",
                         "bad accelerations: the simulation became unstable and was reset"};
  const int kinds[] = {mjWARN_CONTACTFULL, mjWARN_CNSTRFULL, mjWARN_BADQACC};
  for (int i = 0; i < 3; ++i) {
    if (d->warning[kinds[i]].number > warnings_before[kinds[i]]) {
      report.warnings.push_back(names[i]);
      report.all_at_rest = false;
    }
  }
  report.wall_time =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace traytwin::sim

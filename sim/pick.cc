#include "sim/pick.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <stdexcept>

#include "common/errors.h"
#include "common/units.h"
#include "sim/cell_limits.h"
#include "sim/mjcf_builder.h"

namespace traytwin::sim {
namespace {

// Parts whose centre stands within this many pitches of the target's are live: the eight
// neighbours of a full tray (1.41 pitches away) and whatever leans or lies between them.
constexpr double kLiveRadiusPitches = 1.6;
// A neighbour that moved more than these was disturbed by the pick.
constexpr double kDisturbedShift = 1e-3;
constexpr double kDisturbedTurn = 2 * kPi / 180;
// The jaws count as closed on nothing when the pads come closer than this.
constexpr double kEmptyGrip = 5e-4;
// After a failed pick: time for whatever the gripper let go of to come to rest.
constexpr double kFallTime = 0.25;
// Holes within this many pitches of the target are in the pick's model: every hole a live
// part stands in or leans over.
constexpr double kHoleRadiusPitches = kLiveRadiusPitches + 1.0;

// A height relative to the tray's top surface, in words.
std::string TrayHeight(double z) {
  if (std::fabs(z) < 0.05e-3) return "level with the tray's top";
  return z >= 0 ? Format("%.1f mm above the tray's top", z * 1e3)
                : Format("%.1f mm below the tray's top (in its hole)", -z * 1e3);
}

double AngleBetween(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle();
}

// Why the pads cannot hold the part, when Coulomb says so: its load while lifting, m (g + a),
// against the most their friction holds, 2 mu F.
std::string GripShortfall(const Scene& scene) {
  const double accel = scene.robot.limits.accel[2];
  const double heaviest = HeaviestHeldMass(scene.gripper.force, GripFriction(scene), accel);
  if (scene.part.mass <= heaviest) return "";
  const double hold = 2 * GripFriction(scene) * scene.gripper.force;
  return Format(
      "; the part's load while lifting, m (g + a) = %.2f N, is more than the pads' friction holds, "
      "2 mu F = %.2f N",
      hold * scene.part.mass / heaviest, hold);
}

}  // namespace

const char* FailureName(PickFailure f) {
  switch (f) {
    case PickFailure::kNone:
      return "none";
    case PickFailure::kNoGrasp:
      return "no_grasp";
    case PickFailure::kUnreachable:
      return "unreachable";
    case PickFailure::kJawOnPart:
      return "jaw_on_part";
    case PickFailure::kJawOnTray:
      return "jaw_on_tray";
    case PickFailure::kJawOnNeighbour:
      return "jaw_on_neighbour";
    case PickFailure::kMissed:
      return "missed";
    case PickFailure::kSlipped:
      return "slipped";
    case PickFailure::kDropped:
      return "dropped";
    case PickFailure::kNeighbourKnockedOut:
      return "neighbour_knocked_out";
    case PickFailure::kSimulationError:
      return "simulation_error";
  }
  return "unknown";
}

const char* FailureMeaning(PickFailure f) {
  switch (f) {
    case PickFailure::kNone:
      return "the pick succeeded";
    case PickFailure::kNoGrasp:
      return "perception gave no grasp for the part (its status says why)";
    case PickFailure::kUnreachable:
      return "a waypoint of the pick is outside the arm's workspace or joint limits";
    case PickFailure::kJawOnPart:
      return "a pad landed on the part while descending";
    case PickFailure::kJawOnTray:
      return "a pad landed on the tray while descending";
    case PickFailure::kJawOnNeighbour:
      return "a pad landed on a neighbouring part while descending";
    case PickFailure::kMissed:
      return "the jaws closed with no part between them";
    case PickFailure::kSlipped:
      return "the part stayed in its hole or slid in the pads";
    case PickFailure::kDropped:
      return "the part came out of its hole and fell during the lift or hold";
    case PickFailure::kNeighbourKnockedOut:
      return "the pick pushed a neighbouring part out of its hole";
    case PickFailure::kSimulationError:
      return "MuJoCo failed during the pick; the cell is left as it was before it";
  }
  return "";
}

namespace {

// The pick's own model and the addresses the pick needs in it.
struct PickModel {
  ModelPtr model;
  DataPtr data;
  int arm_qpos[4], arm_dof[4], arm_act[4];
  double lead[4];  // damping / kp of each arm joint
  int finger_qpos = -1, follower_qpos = -1, grip_act = -1, tool_site = -1;
  int pad_geom[2];
  std::vector<int> part_geom, part_qpos, part_qvel;

  PickModel(const std::string& xml, int n_parts)
      : model(LoadModelFromXml(xml)), data(MakeData(model.get())) {
    const mjModel* m = model.get();
    for (int j = 0; j < 4; ++j) {
      const int joint = RequireId(m, mjOBJ_JOINT, mjcf_names::kJoints[j]);
      arm_qpos[j] = m->jnt_qposadr[joint];
      arm_dof[j] = m->jnt_dofadr[joint];
      arm_act[j] = RequireId(m, mjOBJ_ACTUATOR, mjcf_names::kArmActuators[j]);
      lead[j] = m->dof_damping[arm_dof[j]] / m->actuator_gainprm[mjNGAIN * arm_act[j]];
    }
    finger_qpos = m->jnt_qposadr[RequireId(m, mjOBJ_JOINT, mjcf_names::kFingerJoint)];
    follower_qpos = m->jnt_qposadr[RequireId(m, mjOBJ_JOINT, mjcf_names::kFollowerFingerJoint)];
    grip_act = RequireId(m, mjOBJ_ACTUATOR, mjcf_names::kGripActuator);
    tool_site = RequireId(m, mjOBJ_SITE, mjcf_names::kToolSite);
    for (int s = 0; s < 2; ++s) pad_geom[s] = RequireId(m, mjOBJ_GEOM, mjcf_names::kPads[s]);
    for (int i = 0; i < n_parts; ++i) {
      const std::string name = mjcf_names::kPartPrefix + std::to_string(i);
      const int body = RequireId(m, mjOBJ_BODY, name);
      const int joint = m->body_jntadr[body];
      part_geom.push_back(RequireId(m, mjOBJ_GEOM, name));
      part_qpos.push_back(m->jnt_qposadr[joint]);
      part_qvel.push_back(m->jnt_dofadr[joint]);
    }
  }

  Eigen::Isometry3d PartPose(int i) const {
    const mjtNum* q = data->qpos + part_qpos[i];
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.translation() = Eigen::Vector3d(q[0], q[1], q[2]);
    X.linear() = Eigen::Quaterniond(q[3], q[4], q[5], q[6]).normalized().toRotationMatrix();
    return X;
  }

  Eigen::Isometry3d ToolPose() const {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.translation() = Eigen::Map<const Eigen::Vector3d>(data->site_xpos + 3 * tool_site);
    X.linear() = Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>>(data->site_xmat +
                                                                                9 * tool_site);
    return X;
  }

  control::JointPosition Arm() const {
    const mjtNum* q = data->qpos;
    return {q[arm_qpos[0]], q[arm_qpos[1]], q[arm_qpos[2]], q[arm_qpos[3]]};
  }

  // One physics step tracking `segment` at its time t.
  void Step(const control::Segment& segment, double t, double grip_force) {
    mjData* d = data.get();
    const auto q = control::AsArray(segment.move.PositionAt(t));
    const auto v = control::AsArray(segment.move.VelocityAt(t));
    for (int j = 0; j < 4; ++j) {
      d->ctrl[arm_act[j]] = q[j] + lead[j] * v[j];
      // the servo drives carry the arm's own weight, as an industrial controller's do
      d->qfrc_applied[arm_dof[j]] = d->qfrc_bias[arm_dof[j]];
    }
    if (segment.kind == control::SegmentKind::kClose) d->ctrl[grip_act] = grip_force;
    if (segment.kind == control::SegmentKind::kOpen) d->ctrl[grip_act] = -grip_force;
    mj_step(model.get(), d);
  }
};

}  // namespace

std::string RecordingMjcf(const Cell& cell, const PickRecording& recording) {
  MjcfOptions options;
  options.tray_visual = true;
  options.static_parts = recording.static_parts;
  return BuildMjcf(cell.scene(), recording.layout, cell.part_geometry(), options);
}

PickSimulator::PickSimulator(Cell* cell) : cell_(cell), removed_(cell->num_parts(), 0) {}

double PickSimulator::LowestPoint(int k) const {
  return LowestPointZ(cell_->PartPose(k), cell_->layout().part);
}

void PickSimulator::Remove(int k) {
  removed_[k] = 1;
  mjModel* m = cell_->mutable_model();
  mjData* d = cell_->data();
  m->geom_contype[cell_->part_geom(k)] = 0;
  m->geom_conaffinity[cell_->part_geom(k)] = 0;
  const PartJoint& j = cell_->part_joint(k);
  const double spacing = 3 * cell_->layout().part.length;
  const double q[7] = {spacing * k, 0, -5.0, 1, 0, 0, 0};
  std::copy(q, q + 7, d->qpos + j.qpos);
  for (int c = 0; c < 6; ++c) d->qvel[j.qvel + c] = 0;
  mj_kinematics(m, d);
}

PickOutcome PickSimulator::Execute(int target, const control::PickPlan& plan,
                                   PickRecording* recording) {
  PickOutcome out;
  const Scene& scene = cell_->scene();
  const Layout& layout = cell_->layout();
  const int n = cell_->num_parts();
  std::vector<const control::Segment*> phase;
  for (const auto& s : plan.segments) {
    if (s.contact_phase) phase.push_back(&s);
  }
  if (removed_[target])
    throw std::invalid_argument("part " + std::to_string(target) + " was picked already");
  if (!plan.ok || phase.empty()) {
    out.failure = PickFailure::kUnreachable;
    out.detail = plan.ok ? "the plan has no contact phase" : plan.reason;
    return out;
  }

  // the pick's model: the holes around the target and the parts that can be touched
  std::vector<Eigen::Isometry3d> before(n);
  for (int k = 0; k < n; ++k) before[k] = cell_->PartPose(k);
  const Eigen::Vector3d centre = before[target].translation();
  const double pitch = scene.tray.pitch;
  Layout local = layout;
  local.holes.clear();
  local.parts.clear();
  for (const HolePlacement& h : layout.holes) {
    const Eigen::Vector3d dp = h.X_WH.translation() - centre;
    if (std::hypot(dp.x(), dp.y()) < kHoleRadiusPitches * pitch) local.holes.push_back(h);
  }
  std::vector<int> live{target};
  std::vector<Eigen::Isometry3d> others;
  for (int k = 0; k < n; ++k) {
    if (removed_[k] || k == target) continue;
    const Eigen::Vector3d dp = before[k].translation() - centre;
    if (std::hypot(dp.x(), dp.y()) < kLiveRadiusPitches * pitch) {
      live.push_back(k);
    } else {
      others.push_back(before[k]);
    }
  }
  for (int k : live) {
    PartPlacement p = layout.parts[k];
    p.X_WP = before[k];
    local.parts.push_back(p);
  }
  out.live_parts = static_cast<int>(live.size());
  MjcfOptions options;
  options.tray_visual = false;
  PickModel pm(BuildMjcf(scene, local, cell_->part_geometry(), options), out.live_parts);
  const mjModel* m = pm.model.get();
  mjData* d = pm.data.get();
  const mjData* cell_d = cell_->data();
  for (size_t i = 0; i < live.size(); ++i) {
    const PartJoint& j = cell_->part_joint(live[i]);
    std::copy_n(cell_d->qpos + j.qpos, 7, d->qpos + pm.part_qpos[i]);
    std::copy_n(cell_d->qvel + j.qvel, 6, d->qvel + pm.part_qvel[i]);
  }
  std::vector<bool> was_in_hole(n);
  for (int k : live) was_in_hole[k] = InspectPart(cell_d, cell_->part_joint(k), layout, k).in_hole;

  // the arm where the contact phase starts, the gripper open
  const auto q0 = control::AsArray(phase.front()->move.from);
  for (int j = 0; j < 4; ++j) {
    d->qpos[pm.arm_qpos[j]] = q0[j];
    d->ctrl[pm.arm_act[j]] = q0[j];
  }
  const double force = scene.gripper.force;
  d->ctrl[pm.grip_act] = -force;
  mj_forward(m, d);

  const double dt = m->opt.timestep;
  const double tray_top = layout.X_WT.translation().z();
  const PartDims& dims = layout.part;
  const int frame_every =
      std::max(1, static_cast<int>(std::lround(1.0 / (scene.pick.video_fps * dt))));
  if (recording) {
    recording->layout = local;
    recording->parts = live;
    recording->static_parts = others;
    recording->frame_interval = frame_every * dt;
    recording->qpos.clear();
  }
  auto Record = [&] {
    if (recording && out.steps % frame_every == 0)
      recording->qpos.emplace_back(d->qpos, d->qpos + m->nq);
  };
  auto Run = [&](const control::Segment& seg, const std::function<void()>& after_step) {
    const int steps = std::max(1, static_cast<int>(std::ceil(seg.duration / dt - 1e-9)));
    for (int i = 0; i < steps; ++i) {
      pm.Step(seg, (i + 1) * dt, force);
      ++out.steps;
      Record();
      if (after_step) after_step();
    }
  };
  auto PartInTool = [&] { return Eigen::Isometry3d(pm.ToolPose().inverse() * pm.PartPose(0)); };

  enum Touched { kPart, kNeighbour, kTray };
  double landing[3] = {0, 0, 0};
  int landing_pad[3] = {0, 0, 0};
  auto WatchPads = [&] {
    for (int c = 0; c < d->ncon; ++c) {
      const mjContact& con = d->contact[c];
      for (int s = 0; s < 2; ++s) {
        if (con.geom1 != pm.pad_geom[s] && con.geom2 != pm.pad_geom[s]) continue;
        const int other = con.geom1 == pm.pad_geom[s] ? con.geom2 : con.geom1;
        mjtNum f[6];
        mj_contactForce(m, d, c, f);
        int what = kTray;
        if (other == pm.part_geom[0]) {
          what = kPart;
        } else if (m->geom_group[other] == kGroupParts) {
          what = kNeighbour;
        }
        if (f[0] > landing[what]) {
          landing[what] = f[0];
          landing_pad[what] = s;
        }
      }
    }
  };
  double highest_lift = -1;
  auto WatchLift = [&] {
    highest_lift = std::max(highest_lift, LowestPointZ(pm.PartPose(0), dims) - tray_top);
  };

  Record();
  Eigen::Isometry3d held_ref = Eigen::Isometry3d::Identity();
  bool stopped = false;
  for (const control::Segment* seg : phase) {
    const bool descending = seg->name == "descend" || seg->name == "dwell";
    const bool lifting = seg->name == "lift" || seg->name == "hold";
    Run(*seg, descending ? std::function<void()>(WatchPads)
              : lifting  ? std::function<void()>(WatchLift)
                         : std::function<void()>());
    if (descending) {
      const int worst = static_cast<int>(std::max_element(landing, landing + 3) - landing);
      out.landing_force = landing[worst];
      if (landing[worst] > scene.pick.landing_force) {
        static const PickFailure kind[3] = {PickFailure::kJawOnPart, PickFailure::kJawOnNeighbour,
                                            PickFailure::kJawOnTray};
        static const char* what[3] = {"the part", "a neighbouring part", "the tray"};
        out.failure = kind[worst];
        out.detail = std::string(landing_pad[worst] == 0 ? "the left" : "the right") +
                     Format(" pad pressed %.1f N on ", landing[worst]) + what[worst] +
                     " while descending";
        stopped = true;
        break;
      }
    }
    if (seg->kind == control::SegmentKind::kClose) {
      out.grip_width = scene.gripper.opening - d->qpos[pm.finger_qpos] - d->qpos[pm.follower_qpos];
      if (out.grip_width < kEmptyGrip) {
        out.failure = PickFailure::kMissed;
        out.detail =
            Format("the jaws closed to %.1f mm with no part between them", out.grip_width * 1e3);
        stopped = true;
        break;
      }
    }
    // the lift is done and the hold starts: from here on the part must not move in the pads
    if (seg->name == "lift") held_ref = PartInTool();
  }

  if (!stopped) {
    const Eigen::Isometry3d held = PartInTool();
    out.slip = (held.translation() - held_ref.translation()).norm();
    out.lift = LowestPointZ(pm.PartPose(0), dims) - tray_top;
    const Eigen::Vector3d p = held.translation();
    const GripperConfig& g = scene.gripper;
    const bool between = std::fabs(p.x()) < 0.5 * g.opening &&
                         std::fabs(p.y()) < 0.5 * g.pad_width + dims.radius &&
                         p.z() > -0.5 * dims.length && p.z() < g.pad_height + 0.5 * dims.length;
    if (out.lift >= scene.pick.success_margin && between && out.slip <= scene.pick.max_slip) {
      out.success = true;
    } else if (out.lift < scene.pick.success_margin && highest_lift >= scene.pick.success_margin) {
      out.failure = PickFailure::kDropped;
      out.detail = "the part's lowest point rose to " + TrayHeight(highest_lift) +
                   ", then it fell to " + TrayHeight(out.lift);
    } else {
      out.failure = PickFailure::kSlipped;
      if (out.lift < scene.pick.success_margin) {
        out.detail =
            "the pads lifted without the part: its lowest point is " + TrayHeight(out.lift) +
            Format(" after the lift (%.1f mm above needed)", scene.pick.success_margin * 1e3);
      } else if (!between) {
        out.detail = "the part is no longer between the pads";
      } else {
        out.detail = Format("the part slid %.2f mm in the pads during the hold (%.2f mm allowed)",
                            out.slip * 1e3, scene.pick.max_slip * 1e3);
      }
    }
    out.detail += GripShortfall(scene);
  }

  if (!out.success) {
    // let go and withdraw to the travel height; what the gripper held falls back
    const control::JointLimits z_limits = control::VerticalLimits(scene.robot.limits, scene.pick);
    const control::JointPosition here = pm.Arm();
    control::JointPosition up = here;
    up.j3 = phase.front()->move.from.j3;
    const control::Segment open =
        control::StillSegment("open", control::SegmentKind::kOpen, here,
                              0.5 * scene.gripper.opening / scene.gripper.closing_speed, false);
    const control::Segment withdraw =
        control::MoveSegment("withdraw", here, up, z_limits, 1.0, false);
    const control::Segment fall =
        control::StillSegment("fall", control::SegmentKind::kWait, up, kFallTime, false);
    for (const control::Segment* seg : {&open, &withdraw, &fall}) Run(*seg, {});
  }
  out.simulated_time = out.steps * dt;
  // the parts' poses back to the cell, at rest
  mjData* cd = cell_->data();
  for (size_t i = 0; i < live.size(); ++i) {
    const PartJoint& j = cell_->part_joint(live[i]);
    std::copy_n(d->qpos + pm.part_qpos[i], 7, cd->qpos + j.qpos);
    for (int c = 0; c < 6; ++c) cd->qvel[j.qvel + c] = 0;
  }
  mj_kinematics(cell_->model(), cd);

  // what the pick did to the neighbours
  for (int k : live) {
    if (k == target) continue;
    const Eigen::Isometry3d after = cell_->PartPose(k);
    const double shift = (after.translation() - before[k].translation()).norm();
    const double turn = AngleBetween(before[k].linear(), after.linear());
    if (shift > kDisturbedShift || turn > kDisturbedTurn) out.disturbed.push_back(k);
    if (was_in_hole[k] && !InspectPart(cd, cell_->part_joint(k), layout, k).in_hole) {
      out.knocked_out.push_back(k);
    }
  }
  if (out.success && !out.knocked_out.empty()) {
    out.success = false;
    out.failure = PickFailure::kNeighbourKnockedOut;
    const PartPlacement& p = layout.parts[out.knocked_out.front()];
    out.detail = "the part in hole [" + std::to_string(p.row) + ", " + std::to_string(p.col) +
                 "] was pushed out of its hole";
  }
  // a part carried away leaves the cell
  if (out.success || out.failure == PickFailure::kNeighbourKnockedOut) Remove(target);
  return out;
}

}  // namespace traytwin::sim

#include "sim/pick.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "common/errors.h"
#include "common/units.h"
#include "sim/cell_limits.h"
#include "sim/mjcf_builder.h"
#include "sim/pick_model.h"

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

// The parts a pick can touch: the target and every part standing within kLiveRadiusPitches of
// it, in a layout of their own with the holes around them. The others cannot be touched.
struct PickScope {
  std::vector<Eigen::Isometry3d> before;  // every part's pose in the cell before the pick
  std::vector<int> live;                  // the cell's index of each live part, the target first
  std::vector<Eigen::Isometry3d> others;  // the parts left out, where they stand
  Layout local;                           // the holes and live parts of the pick's model
};

// The scope of a pick on part `target`, leaving out the parts picked already.
PickScope ScopeOf(const Cell& cell, const std::vector<char>& removed, int target) {
  const Layout& layout = cell.layout();
  const int n = cell.num_parts();
  PickScope s;
  s.before.resize(n);
  for (int k = 0; k < n; ++k) s.before[k] = cell.PartPose(k);
  const Eigen::Vector3d centre = s.before[target].translation();
  const double pitch = cell.scene().tray.pitch;
  s.local = layout;
  s.local.holes.clear();
  s.local.parts.clear();
  for (const HolePlacement& h : layout.holes) {
    const Eigen::Vector3d dp = h.X_WH.translation() - centre;
    if (std::hypot(dp.x(), dp.y()) < kHoleRadiusPitches * pitch) s.local.holes.push_back(h);
  }
  s.live.push_back(target);
  for (int k = 0; k < n; ++k) {
    if (removed[k] || k == target) continue;
    const Eigen::Vector3d dp = s.before[k].translation() - centre;
    if (std::hypot(dp.x(), dp.y()) < kLiveRadiusPitches * pitch) {
      s.live.push_back(k);
    } else {
      s.others.push_back(s.before[k]);
    }
  }
  for (int k : s.live) {
    PartPlacement p = layout.parts[k];
    p.X_WP = s.before[k];
    s.local.parts.push_back(p);
  }
  return s;
}

// The pick's model has no tray mesh to draw: nothing renders it.
MjcfOptions PickMjcfOptions() {
  MjcfOptions options;
  options.tray_visual = false;
  return options;
}

// One pick in its own model, phase by phase (PickSimulator::Execute runs them in turn): the
// contact phase's segments with the pads and the lift watched, the verdict on the held part,
// letting go after a failure, the parts back to the cell and what happened to the neighbours.
class PickRun {
 public:
  // The pick's model with the live parts as the cell has them, the arm where the contact phase
  // starts and the gripper open.
  PickRun(Cell& cell, PickScope scope, std::vector<const control::Segment*> phase,
          PickRecording* recording);

  // Tracks the contact phase's segments; false when the pick stopped in it (a pad landed too
  // hard, or the jaws closed on nothing).
  bool ContactPhase();
  // After the hold: the part is held, or why not.
  void JudgeHold();
  // Opens the gripper and withdraws to the travel height; what the gripper held falls back.
  void LetGo();
  // The pick's simulated time, and the live parts' poses back to the cell, at rest.
  void ReturnParts();
  // Which neighbours the pick moved or pushed out of their holes; a push-out fails the pick.
  void JudgeNeighbours();

  PickOutcome& outcome() { return out_; }

 private:
  // What is watched after each step of a segment.
  enum Watch { kNothing, kPads, kLift };
  // What a pad can land on.
  enum Touched { kPart, kNeighbour, kTray };

  void Record();
  void Run(const control::Segment& seg, Watch watch);
  void WatchPads();
  void WatchLift();
  bool PadLanded();
  bool ClosedOnNothing();
  Eigen::Isometry3d PartInTool() const {
    return Eigen::Isometry3d(pm_.ToolPose().inverse() * pm_.PartPose(0));
  }

  Cell& cell_;
  const Scene& scene_;
  const Layout& layout_;
  const PickScope scope_;
  const std::vector<const control::Segment*> phase_;
  PickRecording* recording_;
  PickModel pm_;
  PickOutcome out_;
  std::vector<bool> was_in_hole_;
  double dt_ = 0, tray_top_ = 0, force_ = 0;
  int frame_every_ = 1;
  // the hardest press of a pad on each kind of thing while descending, and which pad it was
  double landing_[3] = {0, 0, 0};
  int landing_pad_[3] = {0, 0, 0};
  double highest_lift_ = -1;  // the part's lowest point's highest rise above the tray's top
  Eigen::Isometry3d held_ref_ = Eigen::Isometry3d::Identity();  // the part in the tool at lift
};

PickRun::PickRun(Cell& cell, PickScope scope, std::vector<const control::Segment*> phase,
                 PickRecording* recording)
    : cell_(cell),
      scene_(cell.scene()),
      layout_(cell.layout()),
      scope_(std::move(scope)),
      phase_(std::move(phase)),
      recording_(recording),
      pm_(BuildMjcf(scene_, scope_.local, cell.part_geometry(), PickMjcfOptions()),
          static_cast<int>(scope_.live.size())) {
  out_.live_parts = static_cast<int>(scope_.live.size());
  const mjModel* m = pm_.model.get();
  mjData* d = pm_.data.get();
  const mjData* cell_d = cell_.data();
  for (size_t i = 0; i < scope_.live.size(); ++i) {
    const PartJoint& j = cell_.part_joint(scope_.live[i]);
    std::copy_n(cell_d->qpos + j.qpos, 7, d->qpos + pm_.part_qpos[i]);
    std::copy_n(cell_d->qvel + j.qvel, 6, d->qvel + pm_.part_qvel[i]);
  }
  was_in_hole_.resize(cell_.num_parts());
  for (int k : scope_.live)
    was_in_hole_[k] = InspectPart(cell_d, cell_.part_joint(k), layout_, k).in_hole;

  // the arm where the contact phase starts, the gripper open
  const auto q0 = control::AsArray(phase_.front()->move.from);
  for (int j = 0; j < 4; ++j) {
    d->qpos[pm_.arm_qpos[j]] = q0[j];
    d->ctrl[pm_.arm_act[j]] = q0[j];
  }
  force_ = scene_.gripper.force;
  d->ctrl[pm_.grip_act] = -force_;
  mj_forward(m, d);

  dt_ = m->opt.timestep;
  tray_top_ = layout_.X_WT.translation().z();
  frame_every_ = std::max(1, static_cast<int>(std::lround(1.0 / (scene_.pick.video_fps * dt_))));
  if (recording_) {
    recording_->layout = scope_.local;
    recording_->parts = scope_.live;
    recording_->static_parts = scope_.others;
    recording_->frame_interval = frame_every_ * dt_;
    recording_->qpos.clear();
  }
}

// The model's qpos as a frame of the recording, at the video's frame rate.
void PickRun::Record() {
  if (recording_ && out_.steps % frame_every_ == 0)
    recording_->qpos.emplace_back(pm_.data->qpos, pm_.data->qpos + pm_.model->nq);
}

// Steps through `seg` (at least one step), watching what `watch` says after each.
void PickRun::Run(const control::Segment& seg, Watch watch) {
  const int steps = std::max(1, static_cast<int>(std::ceil(seg.duration / dt_ - 1e-9)));
  for (int i = 0; i < steps; ++i) {
    pm_.Step(seg, (i + 1) * dt_, force_);
    ++out_.steps;
    Record();
    if (watch == kPads) WatchPads();
    if (watch == kLift) WatchLift();
  }
}

// The hardest normal force of each pad's contacts so far, by what the pad touches.
void PickRun::WatchPads() {
  const mjModel* m = pm_.model.get();
  const mjData* d = pm_.data.get();
  for (int c = 0; c < d->ncon; ++c) {
    const mjContact& con = d->contact[c];
    for (int s = 0; s < 2; ++s) {
      if (con.geom1 != pm_.pad_geom[s] && con.geom2 != pm_.pad_geom[s]) continue;
      const int other = con.geom1 == pm_.pad_geom[s] ? con.geom2 : con.geom1;
      mjtNum f[6];
      mj_contactForce(m, d, c, f);
      int what = kTray;
      if (other == pm_.part_geom[0]) {
        what = kPart;
      } else if (m->geom_group[other] == kGroupParts) {
        what = kNeighbour;
      }
      if (f[0] > landing_[what]) {
        landing_[what] = f[0];
        landing_pad_[what] = s;
      }
    }
  }
}

// The highest the part's lowest point rose above the tray's top during the lift and hold.
void PickRun::WatchLift() {
  highest_lift_ = std::max(highest_lift_, LowestPointZ(pm_.PartPose(0), layout_.part) - tray_top_);
}

// After a descending segment: true, the pick failed, when a pad pressed harder than the
// scene's landing force on something.
bool PickRun::PadLanded() {
  const int worst = static_cast<int>(std::max_element(landing_, landing_ + 3) - landing_);
  out_.landing_force = landing_[worst];
  if (landing_[worst] > scene_.pick.landing_force) {
    static const PickFailure kind[3] = {PickFailure::kJawOnPart, PickFailure::kJawOnNeighbour,
                                        PickFailure::kJawOnTray};
    static const char* what[3] = {"the part", "a neighbouring part", "the tray"};
    out_.failure = kind[worst];
    out_.detail = std::string(landing_pad_[worst] == 0 ? "the left" : "the right") +
                  Format(" pad pressed %.1f N on ", landing_[worst]) + what[worst] +
                  " while descending";
    return true;
  }
  return false;
}

// After the close: true, the pick failed, when the jaws closed with nothing between them.
bool PickRun::ClosedOnNothing() {
  const mjData* d = pm_.data.get();
  out_.grip_width = scene_.gripper.opening - d->qpos[pm_.finger_qpos] - d->qpos[pm_.follower_qpos];
  if (out_.grip_width < kEmptyGrip) {
    out_.failure = PickFailure::kMissed;
    out_.detail =
        Format("the jaws closed to %.1f mm with no part between them", out_.grip_width * 1e3);
    return true;
  }
  return false;
}

bool PickRun::ContactPhase() {
  Record();
  for (const control::Segment* seg : phase_) {
    const bool descending = seg->name == "descend" || seg->name == "dwell";
    const bool lifting = seg->name == "lift" || seg->name == "hold";
    Run(*seg, descending ? kPads : lifting ? kLift : kNothing);
    if (descending && PadLanded()) return false;
    if (seg->kind == control::SegmentKind::kClose && ClosedOnNothing()) return false;
    // the lift is done and the hold starts: from here on the part must not move in the pads
    if (seg->name == "lift") held_ref_ = PartInTool();
  }
  return true;
}

void PickRun::JudgeHold() {
  const PartDims& dims = layout_.part;
  const control::PickOptions& pick = scene_.pick;
  const Eigen::Isometry3d held = PartInTool();
  out_.slip = (held.translation() - held_ref_.translation()).norm();
  out_.lift = LowestPointZ(pm_.PartPose(0), dims) - tray_top_;
  const Eigen::Vector3d p = held.translation();
  const GripperConfig& g = scene_.gripper;
  const bool between = std::fabs(p.x()) < 0.5 * g.opening &&
                       std::fabs(p.y()) < 0.5 * g.pad_width + dims.radius &&
                       p.z() > -0.5 * dims.length && p.z() < g.pad_height + 0.5 * dims.length;
  if (out_.lift >= pick.success_margin && between && out_.slip <= pick.max_slip) {
    out_.success = true;
  } else if (out_.lift < pick.success_margin && highest_lift_ >= pick.success_margin) {
    out_.failure = PickFailure::kDropped;
    out_.detail = "the part's lowest point rose to " + TrayHeight(highest_lift_) +
                  ", then it fell to " + TrayHeight(out_.lift);
  } else {
    out_.failure = PickFailure::kSlipped;
    if (out_.lift < pick.success_margin) {
      out_.detail = "the pads lifted without the part: its lowest point is " +
                    TrayHeight(out_.lift) +
                    Format(" after the lift (%.1f mm above needed)", pick.success_margin * 1e3);
    } else if (!between) {
      out_.detail = "the part is no longer between the pads";
    } else {
      out_.detail = Format("the part slid %.2f mm in the pads during the hold (%.2f mm allowed)",
                           out_.slip * 1e3, pick.max_slip * 1e3);
    }
  }
  out_.detail += GripShortfall(scene_);
}

void PickRun::LetGo() {
  const control::JointLimits z_limits = control::VerticalLimits(scene_.robot.limits, scene_.pick);
  const control::JointPosition here = pm_.Arm();
  control::JointPosition up = here;
  up.j3 = phase_.front()->move.from.j3;
  const control::Segment open =
      control::StillSegment("open", control::SegmentKind::kOpen, here,
                            0.5 * scene_.gripper.opening / scene_.gripper.closing_speed, false);
  const control::Segment withdraw =
      control::MoveSegment("withdraw", here, up, z_limits, 1.0, false);
  const control::Segment fall =
      control::StillSegment("fall", control::SegmentKind::kWait, up, kFallTime, false);
  for (const control::Segment* seg : {&open, &withdraw, &fall}) Run(*seg, kNothing);
}

void PickRun::ReturnParts() {
  out_.simulated_time = out_.steps * dt_;
  const mjData* d = pm_.data.get();
  mjData* cd = cell_.data();
  for (size_t i = 0; i < scope_.live.size(); ++i) {
    const PartJoint& j = cell_.part_joint(scope_.live[i]);
    std::copy_n(d->qpos + pm_.part_qpos[i], 7, cd->qpos + j.qpos);
    for (int c = 0; c < 6; ++c) cd->qvel[j.qvel + c] = 0;
  }
  mj_kinematics(cell_.model(), cd);
}

void PickRun::JudgeNeighbours() {
  const int target = scope_.live.front();
  const mjData* cd = cell_.data();
  for (int k : scope_.live) {
    if (k == target) continue;
    const Eigen::Isometry3d after = cell_.PartPose(k);
    const Eigen::Isometry3d& before = scope_.before[k];
    const double shift = (after.translation() - before.translation()).norm();
    const double turn = AngleBetween(before.linear(), after.linear());
    if (shift > kDisturbedShift || turn > kDisturbedTurn) out_.disturbed.push_back(k);
    if (was_in_hole_[k] && !InspectPart(cd, cell_.part_joint(k), layout_, k).in_hole) {
      out_.knocked_out.push_back(k);
    }
  }
  if (out_.success && !out_.knocked_out.empty()) {
    out_.success = false;
    out_.failure = PickFailure::kNeighbourKnockedOut;
    const PartPlacement& p = layout_.parts[out_.knocked_out.front()];
    out_.detail = "the part in hole [" + std::to_string(p.row) + ", " + std::to_string(p.col) +
                  "] was pushed out of its hole";
  }
}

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
  std::vector<const control::Segment*> phase;
  for (const auto& s : plan.segments) {
    if (s.contact_phase) phase.push_back(&s);
  }
  if (removed_[target])
    throw std::invalid_argument("part " + std::to_string(target) + " was picked already");
  if (!plan.ok || phase.empty()) {
    PickOutcome out;
    out.failure = PickFailure::kUnreachable;
    out.detail = plan.ok ? "the plan has no contact phase" : plan.reason;
    return out;
  }
  PickRun run(*cell_, ScopeOf(*cell_, removed_, target), std::move(phase), recording);
  if (run.ContactPhase()) run.JudgeHold();
  const PickOutcome& out = run.outcome();
  if (!out.success) run.LetGo();
  run.ReturnParts();
  run.JudgeNeighbours();
  // a part carried away leaves the cell
  if (out.success || out.failure == PickFailure::kNeighbourKnockedOut) Remove(target);
  return out;
}

}  // namespace traytwin::sim

#pragma once
/// The contact phase of a pick, simulated: the arm tracks the planned descent, the gripper
/// closes with its limited force, the arm lifts and holds, and the physics decides whether the
/// part came out of its hole held between the pads.
///
/// Only what the gripper can touch is live: each pick runs in a model of its own that holds the
/// arm, the target part, every part standing within 1.6 pitches of it and the holes around
/// them, with the same geometry and contact parameters as the cell. The solver then works on a
/// handful of bodies instead of the whole tray. The free-space transits (to the part, to the
/// drop-off) touch nothing and are timed, not simulated.

#include <mujoco/mujoco.h>

#include <functional>
#include <string>
#include <vector>

#include "control/pick_plan.h"
#include "sim/cell.h"
#include "sim/layout.h"

namespace traytwin::sim {

enum class PickFailure {
  kNone,
  kNoGrasp,              ///< perception gave no grasp for the part
  kUnreachable,          ///< a waypoint of the pick is outside the arm's workspace or limits
  kJawOnPart,            ///< a pad landed on the part during the descent
  kJawOnTray,            ///< a pad landed on the tray
  kJawOnNeighbour,       ///< a pad landed on a neighbouring part
  kMissed,               ///< the jaws closed with no part between them
  kSlipped,              ///< the part stayed in its hole or slid in the pads
  kDropped,              ///< the part came out of its hole and fell during the lift or hold
  kNeighbourKnockedOut,  ///< the pick pushed a neighbouring part out of its hole
  kSimulationError,      ///< MuJoCo failed during the pick (unstable contact, bad state)
};
inline constexpr int kNumPickFailures = 11;

/// Snake-case name used in results.json ("jaw_on_part").
const char* FailureName(PickFailure failure);
/// One sentence of what it means.
const char* FailureMeaning(PickFailure failure);

struct PickOutcome {
  bool success = false;
  PickFailure failure = PickFailure::kNone;
  std::string detail;            ///< what happened, with figures
  double lift = 0;               ///< the part's lowest point above the tray's top after the hold
  double slip = 0;               ///< how far the part moved in the pads during the hold
  double grip_width = 0;         ///< between the pads once closed
  double landing_force = 0;      ///< largest pad contact force during the descent, N
  std::vector<int> knocked_out;  ///< neighbours pushed out of their holes
  std::vector<int> disturbed;    ///< neighbours moved by over 1 mm or 2 degrees
  int live_parts = 0;            ///< parts in contact during the pick, the target included
  int steps = 0;
  double simulated_time = 0;
};

/// The arm and parts of one pick, sampled at the video frame rate: enough to draw it again.
struct PickRecording {
  Layout layout;                                ///< the holes and live parts the pick simulated
  std::vector<int> parts;                       ///< cell part index of each live part body
  std::vector<Eigen::Isometry3d> static_parts;  ///< the other parts still in the cell
  double frame_interval = 0;                    ///< simulated seconds between frames
  std::vector<std::vector<mjtNum>> qpos;        ///< the pick model's qpos at each frame
};

/// MJCF of a recorded pick with the tray and the other parts drawn, for rendering its frames
/// (same joints as the simulated one, so a recorded qpos poses it).
std::string RecordingMjcf(const Cell& cell, const PickRecording& recording);

class PickSimulator {
 public:
  explicit PickSimulator(Cell* cell);

  /// Runs the contact phase of `plan` (the segments with contact_phase set) on part k, the arm
  /// starting at the first such segment, in a model of the holes and parts around part k
  /// (the other parts cannot be touched and are left out). The parts' end poses go back to the
  /// cell. On success the part leaves the cell to the drop-off; on failure the gripper opens,
  /// the arm withdraws to the travel height and whatever it held falls back and comes to rest.
  PickOutcome Execute(int k, const control::PickPlan& plan, PickRecording* recording = nullptr);

  bool removed(int k) const { return removed_[k] != 0; }
  /// Takes part k out of the cell (parked below the table, no contacts).
  void Remove(int k);
  /// The part's lowest point, world z, where the cell has it now.
  double LowestPoint(int k) const;

 private:
  Cell* cell_;
  std::vector<char> removed_;
};

}  // namespace traytwin::sim

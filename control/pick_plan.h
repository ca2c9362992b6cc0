#pragma once
/// The pick sequence of one part as joint-space segments: move above the grasp at the travel
/// height with the wrist turned to the grasp yaw, descend, let the arm settle, close, lift the
/// part clear of the tray, hold, carry it to the drop-off and release it. Every waypoint is
/// solved with the inverse kinematics and checked against the joint limits before any segment
/// is returned, so an unreachable pick is refused as a whole with the reason of the first
/// waypoint that fails.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "common/gripper_shape.h"
#include "common/yaml_fields.h"
#include "control/scara_model.h"
#include "control/trajectory.h"

namespace traytwin::control {

/// When the cell looks at the tray again: one frame for the whole tray; a frame before every
/// pick, as the paper's cell perceives part by part (a neighbour a pick moved is then seen where
/// it is); or a frame after a failed pick, which may have moved its neighbours.
enum class Reperceive { kOnce, kEveryPick, kAfterFailure };
const char* ReperceiveName(Reperceive policy);

/// The order of the picks: row by row (from the row nearest the drop-off, alternating, as a
/// teach-pendant program goes), or the parts whose grasps have the most room from their
/// neighbours first, so that those with the least wait until their neighbours are gone.
enum class PickOrderRule { kRowMajor, kClearanceFirst };
const char* PickOrderName(PickOrderRule rule);

/// How the arm picks; loaded from the scene's `pick:` section.
struct PickOptions {
  Reperceive reperceive = Reperceive::kOnce;
  PickOrderRule order = PickOrderRule::kRowMajor;
  /// Tool point at the release, world (the drop-off chute).
  Eigen::Vector3d dropoff{-0.05, -0.20, 0.06};
  /// Open-tool transits and the carried part clear the highest part top by this much.
  double travel_clearance = 0.008;
  /// The pads' bottom stays at least this far above the tray's top surface.
  double floor_clearance = 0.001;
  /// Speed of the descent to the grasp and of the lift, tool along z.
  double z_speed = 0.15;
  /// Share of the joints' rated speeds used for transits (0-1].
  double transit_speed_scale = 1.0;
  /// Wait after the descent, before closing, for the arm to come to rest.
  double dwell = 0.02;
  /// After the gripper reaches its force, before lifting.
  double grip_settle = 0.05;
  /// Held still after the lift before the grasp is judged.
  double hold = 0.15;
  /// Success: the part's lowest point is this far above the tray's top surface after the
  /// hold, it still lies between the pads, and it slid less than `max_slip` in them during the
  /// hold.
  double success_margin = 0.005;
  double max_slip = 0.0005;
  /// A pad contact force above this during the descent is a crash: the jaw landed on something.
  double landing_force = 3.0;
  /// Video of failed picks from the side camera.
  double video_fps = 60;

  void Fields(yaml::FieldVisitor& v);
  /// Empty when every field lies within its range (the schema table's); else the first that does
  /// not.
  yaml::FieldError Validate() const;
};

/// What the plan needs to know about the cell and the gripper.
struct PickCell {
  double tray_top_z = 0;     ///< the tray's top surface
  double highest_top_z = 0;  ///< the highest point of any part standing in the tray
  GripperShape gripper;
  /// Of each pad, m/s: the scene's `gripper.closing_speed_mm_s`; no default of its own (0 is
  /// refused).
  double closing_speed = 0;
};

/// Where to grasp: the pads' centre point, the closing direction's yaw (either sense: the
/// gripper is symmetric) and how far the part reaches below the grasp point.
struct PickTarget {
  Eigen::Vector3d grasp_W = Eigen::Vector3d::Zero();
  double yaw = 0;
  double part_below_grasp = 0.02;
};

enum class SegmentKind {
  kMove,   ///< a joint-space move
  kClose,  ///< the gripper closes (arm still)
  kOpen,   ///< the gripper opens (arm still)
  kWait,   ///< arm and gripper still
};

struct Segment {
  std::string name;
  SegmentKind kind = SegmentKind::kMove;
  /// For kMove the move; for the others a move from and to the same position.
  JointMove move;
  double duration = 0;
  /// Part of the contact phase that the physics simulates (the rest is free-space motion,
  /// timed but not simulated).
  bool contact_phase = false;
};

struct PickPlan {
  bool ok = false;
  std::string reason;  ///< why not, when !ok
  std::vector<Segment> segments;
  JointPosition grasp_q;    ///< at the grasp, pads open
  double tool_grasp_z = 0;  ///< tool point (finger tips) at the grasp
  /// The grasp was raised to keep the pads above the tray.
  double raised_by = 0;
  double cycle_time = 0;  ///< sum of all segments

  /// The position at the end of the plan (the release pose), where the next pick starts.
  JointPosition End() const;
  /// Sum of the segments that the physics simulates.
  double ContactPhaseTime() const;
};

/// A segment in which the arm stands still at q for `duration` (a wait, or the gripper moving).
Segment StillSegment(const std::string& name, SegmentKind kind, const JointPosition& q,
                     double duration, bool contact_phase);
/// A joint move from `from` to `to` as fast as `limits` (speeds scaled by `speed_scale`) allow.
Segment MoveSegment(const std::string& name, const JointPosition& from, const JointPosition& to,
                    const JointLimits& limits, double speed_scale, bool contact_phase);
/// The limits of the vertical moves near the parts: J3 no faster than the pick's z speed.
JointLimits VerticalLimits(const JointLimits& limits, const PickOptions& options);

/// Plans a pick starting from the arm's current joint position `from`.
PickPlan PlanPick(const ScaraModel& model, const JointLimits& limits, const PickOptions& options,
                  const PickCell& cell, const PickTarget& target, const JointPosition& from);

/// Empty if `move` stays within the model's joint limits and `limits`' speeds and
/// accelerations (with a small tolerance); otherwise what it violates.
std::string CheckMove(const ScaraModel& model, const JointLimits& limits, const JointMove& move);

}  // namespace traytwin::control

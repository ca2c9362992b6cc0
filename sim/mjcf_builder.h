#pragma once
/// Generates the MuJoCo 2.2.2 MJCF of a scene: the tray (a visual mesh and, per hole, a body
/// of collision boxes: floor tile, wall segments, and a seat under a tilted part), the parts
/// as free bodies, the RGB-D camera, lights, and the SCARA arm with its gripper.
///
/// Geom groups: 0 tray, seats and table (visible); 1 parts; 2 robot; 3 tray collision boxes
/// (hidden by default in MuJoCo's viewer and in traytwin's renders).

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "sim/layout.h"
#include "sim/part_geometry.h"
#include "sim/scene.h"

namespace traytwin::sim {

/// Names of model objects that other code looks up.
namespace mjcf_names {
inline constexpr const char* kCamera = "rgbd";
/// The stereo depth model's viewpoints (only with camera.depth_model: stereo).
inline constexpr const char* kIrLeft = "ir_left";
inline constexpr const char* kIrRight = "ir_right";
inline constexpr const char* kProjector = "ir_projector";
inline constexpr const char* kPartPrefix = "part_";  ///< body and geom "part_<k>", k = mask_id - 1
inline constexpr const char* kJoints[4] = {"scara_j1", "scara_j2", "scara_j3", "scara_j4"};
inline constexpr const char* kFingerJoint = "finger_left";
/// Follows kFingerJoint through an equality (the gripper's rack and pinion).
inline constexpr const char* kFollowerFingerJoint = "finger_right";
inline constexpr const char* kArmActuators[4] = {"a_j1", "a_j2", "a_j3", "a_j4"};
/// A motor on the left finger: ctrl is the closing force (negative opens).
inline constexpr const char* kGripActuator = "a_grip";
inline constexpr const char* kPads[2] = {"pad_left", "pad_right"};
inline constexpr const char* kToolSite = "tool";  ///< between the finger tips
inline constexpr const char* kParkKey = "park";   ///< keyframe: start poses, arm parked
/// Keyframe of an exported file (MjcfOptions::stock_mujoco): the parts settled, ctrl 0.
inline constexpr const char* kSettledKey = "settled";
}  // namespace mjcf_names

inline constexpr int kGroupTray = 0;
inline constexpr int kGroupParts = 1;
inline constexpr int kGroupRobot = 2;
inline constexpr int kGroupCollision = 3;

struct MjcfOptions {
  /// The tray's visual mesh and the table (only seen, never touched).
  bool tray_visual = true;
  /// Parts drawn at these poses without joints or contacts.
  std::vector<Eigen::Isometry3d> static_parts;
  /// The parts' start poses in the world, one per layout part (a settled state); empty: the
  /// layout's.
  std::vector<Eigen::Isometry3d> part_poses;
  /// A file for stock MuJoCo 2.2.2, which has no run-time collision patch: each hole's floor is
  /// a box in the hole's body instead of the one plane under all holes (whose stock contact with
  /// an upright cylinder fails, sim/plane_cylinder.h); the arm's servos take their targets as
  /// offsets from the parked angles, so ctrl 0 holds the arm parked; keyframes `settled` (ctrl 0)
  /// and `park` (the gripper held open), both at qpos0.
  bool stock_mujoco = false;
};

/// The MJCF document of the holes and parts in `layout` (a cell's whole layout, or the part of
/// it a pick needs), the camera and the arm.
std::string BuildMjcf(const Scene& scene, const Layout& layout, const PartGeometry& part,
                      const MjcfOptions& options = {});

}  // namespace traytwin::sim

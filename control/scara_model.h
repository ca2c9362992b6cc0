#pragma once
/// Kinematics of a 4-DOF SCARA arm (Yamaha YK-XG-like): J1 and J2 revolute about vertical
/// axes, J3 prismatic along z (the quill), J4 the wrist about z.
///
/// Base frame B: origin at the mount point on the table, z up, x the direction J1 = 0 points
/// the arm to. The tool point is the centre between the finger tips. Tool yaw is the angle,
/// about the world z axis, of the gripper's closing direction (its local x axis):
/// base yaw + j1 + j2 + j4. Pinocchio-style: `ScaraModel` holds constants only; the functions
/// keep no state.

#include <Eigen/Geometry>
#include <string>

#include "common/units.h"
#include "common/yaml_fields.h"

namespace traytwin::control {

/// The defaults are a Yamaha YK400XG's (its data sheet): links 225 and 175 mm, a 150 mm quill,
/// J1 +-132 deg, J2 +-150 deg, the wrist +-360 deg.
struct ScaraModel {
  Eigen::Vector3d base_position = Eigen::Vector3d::Zero();  ///< mount point, world
  double base_yaw = 0;
  double link1 = 0.225;         ///< J1 axis to J2 axis
  double link2 = 0.175;         ///< J2 axis to the quill
  double column_height = 0.26;  ///< mount to the arm plane
  double tool_length = 0.095;   ///< arm plane to tool point, quill fully up
  double z_stroke = 0.150;      ///< quill travel down from fully up
  /// Symmetric joint limits, radians.
  double j1_limit = 132.0 * kPi / 180.0;
  double j2_limit = 150.0 * kPi / 180.0;
  double j4_limit = 360.0 * kPi / 180.0;

  /// The keys of a scene's `robot:` section that describe the arm (sim/scene.h).
  void Fields(yaml::FieldVisitor& v);
  /// Empty when every field lies within its range (the schema table's); else the first that does
  /// not.
  yaml::FieldError Validate() const;

  /// World height of the tool point with the quill fully up (J3 = 0) and fully down.
  double ToolTopZ() const { return base_position.z() + column_height - tool_length; }
  double ToolBottomZ() const { return ToolTopZ() - z_stroke; }
};

struct JointPosition {
  double j1 = 0;  ///< radians
  double j2 = 0;  ///< radians
  double j3 = 0;  ///< quill extension down from fully up, metres (0 .. z_stroke)
  double j4 = 0;  ///< radians
};

struct ToolPose {
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  double yaw = 0;
};

ToolPose ForwardKinematics(const ScaraModel& model, const JointPosition& q);

struct IkResult {
  bool ok = false;
  /// Why the target cannot be reached (empty when ok).
  std::string reason;
  JointPosition q;
};

/// Closed-form inverse kinematics. Of the two elbow solutions within the joint limits, the one
/// nearer `seed` (in joint space) is returned. A target outside the workspace or the limits
/// gives ok = false and a reason naming the violated bound.
IkResult InverseKinematics(const ScaraModel& model, const ToolPose& target,
                           const JointPosition& seed = {});

/// Why the gripper cannot reach a grasp (empty when it can): the tool point (the finger tips)
/// sits half a pad height below the grasp point, the pads' centre.
std::string GraspReachProblem(const ScaraModel& model, const Eigen::Vector3d& grasp_W, double yaw,
                              double pad_height);

/// Angle wrapped to [-pi, pi).
double WrapAngle(double a);

}  // namespace traytwin::control

#include "sim/mjcf_builder.h"

#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

#include "common/units.h"
#include "sim/cell_limits.h"
#include "sim/tray_mesh.h"

namespace traytwin::sim {
namespace {

// The arm's position loops, stiff like an industrial SCARA's: 15 N on the tool moves it by
// about 0.1 mm. Each joint's damping is its loop's derivative term (MuJoCo integrates joint
// damping implicitly, so it stays stable); the commanded position leads the reference by
// damping / kp times the reference velocity, which makes the pair a PD loop on the trajectory
// (see sim/pick_model.cc). J1, J2, J4 in N m/rad and N m s/rad, J3 in N/m and N s/m.
struct Servo {
  double kp, damping;
};
constexpr Servo kServo[4] = {{20000, 250}, {10000, 100}, {20000, 300}, {50, 1.5}};
// The gripper motor's inertia seen at each finger.
constexpr double kFingerArmature = 0.1;
// Half the thickness of a hole's floor box in a file for stock MuJoCo.
constexpr double kFloorHalfThickness = 0.0025;

std::string Num(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", std::fabs(x) < 1e-15 ? 0.0 : x);
  return buf;
}

std::string Vec(const Eigen::Vector3d& v) {
  return Num(v.x()) + " " + Num(v.y()) + " " + Num(v.z());
}

std::string Rgba(const Eigen::Vector3d& c, double a = 1.0) { return Vec(c) + " " + Num(a); }

// MuJoCo quaternions are w x y z.
std::string Quat(const Eigen::Matrix3d& R) {
  Eigen::Quaterniond q(R);
  q.normalize();
  if (q.w() < 0) q.coeffs() *= -1;
  return Num(q.w()) + " " + Num(q.x()) + " " + Num(q.y()) + " " + Num(q.z());
}

std::string PoseAttrs(const Eigen::Isometry3d& X) {
  return "pos=\"" + Vec(X.translation()) + "\" quat=\"" + Quat(X.linear()) + "\"";
}

std::string MeshAsset(const std::string& name, const TriangleMesh& mesh) {
  std::string s = "    <mesh name=\"" + name + "\" vertex=\"";
  for (const auto& v : mesh.vertices) s += Vec(v) + " ";
  s += "\" face=\"";
  for (const auto& f : mesh.faces) {
    s += std::to_string(f[0]) + " " + std::to_string(f[1]) + " " + std::to_string(f[2]) + " ";
  }
  return s + "\"/>\n";
}

void Box(std::ostream& out, const char* cls, const Eigen::Vector3d& half,
         const Eigen::Vector3d& centre, double yaw = 0) {
  out << "      <geom class=\"" << cls << "\" type=\"box\" size=\"" << Vec(half) << "\" pos=\""
      << Vec(centre) << "\"";
  if (yaw != 0) out << " euler=\"0 0 " << Num(yaw) << "\"";
  out << "/>\n";
}

// One static body per hole: wall segments from the hole's radius out to half the pitch (their
// tops are the tray's top surface), the posts filling the cell corners the walls leave open,
// the tray border along outer cells, and the seat under a tilted part. The hole floors are one
// plane (see BuildMjcf), or for stock MuJoCo a box under each cell.
void WriteHoleBody(std::ostream& out, const Scene& scene, const Layout& layout,
                   const HolePlacement& hole, bool floor_box) {
  const TrayConfig& tray = scene.tray;
  const double R = layout.hole.radius, D = layout.hole.depth, h = 0.5 * tray.pitch;
  const int n = tray.wall_segments;
  const double wall = h - R;
  const double half_len = h * std::tan(kPi / n);
  const char* cls = "tray_collision";
  out << "    <body name=\"hole_" << hole.row << "_" << hole.col << "\" " << PoseAttrs(hole.X_WH)
      << ">\n";
  if (floor_box) {
    const double t = kFloorHalfThickness;
    Box(out, cls, {h, h, t}, {0, 0, -D - t});
  }
  for (int k = 0; k < n; ++k) {
    const double a = 2 * kPi * k / n;
    const double r = R + 0.5 * wall;
    Box(out, cls, {0.5 * wall, half_len, 0.5 * D}, {r * std::cos(a), r * std::sin(a), -0.5 * D}, a);
  }
  // corner posts: this cell owns its (-x, +y) corner, the last column and row the others
  const double post = std::min(0.586 * h, h - (R + 5e-4) / std::sqrt(2.0));
  const bool last_col = hole.col == tray.cols - 1, last_row = hole.row == tray.rows - 1;
  auto Post = [&](double sx, double sy) {
    Box(out, cls, {post, post, 0.5 * D}, {sx * h, sy * h, -0.5 * D});
  };
  Post(-1, 1);
  if (last_col) Post(1, 1);
  if (last_row) Post(-1, -1);
  if (last_col && last_row) Post(1, -1);
  // the border beyond the outer cells
  const double m = tray.margin;
  if (m > 0) {
    const double mz = -0.5 * D;
    if (hole.row == 0) Box(out, cls, {h, 0.5 * m, 0.5 * D}, {0, h + 0.5 * m, mz});
    if (last_row) Box(out, cls, {h, 0.5 * m, 0.5 * D}, {0, -h - 0.5 * m, mz});
    if (hole.col == 0) Box(out, cls, {0.5 * m, h, 0.5 * D}, {-h - 0.5 * m, 0, mz});
    if (last_col) Box(out, cls, {0.5 * m, h, 0.5 * D}, {h + 0.5 * m, 0, mz});
    for (double sx : {-1.0, 1.0}) {
      for (double sy : {-1.0, 1.0}) {
        const bool owns =
            (sy > 0 ? hole.row == 0 : last_row) && (sx < 0 ? hole.col == 0 : last_col);
        if (owns) {
          Box(out, cls, {0.5 * m, 0.5 * m, 0.5 * D}, {sx * (h + 0.5 * m), sy * (h + 0.5 * m), mz});
        }
      }
    }
  }
  if (hole.has_seat) {
    out << "      <geom name=\"seat_" << hole.row << "_" << hole.col
        << "\" class=\"seat\" type=\"box\" size=\"" << Vec(hole.seat.half_size) << "\" "
        << PoseAttrs(hole.seat.X_HS) << "/>\n";
  }
  out << "    </body>\n";
}

// Static hole bodies never touch each other; excluding their pairs spares the broadphase the
// geom-by-geom filtering of every neighbouring pair.
void WriteExcludes(std::ostream& out, const Layout& layout) {
  out << "  <contact>\n";
  for (size_t a = 0; a < layout.holes.size(); ++a) {
    for (size_t b = a + 1; b < layout.holes.size(); ++b) {
      const HolePlacement &ha = layout.holes[a], &hb = layout.holes[b];
      if (std::abs(ha.row - hb.row) <= 2 && std::abs(ha.col - hb.col) <= 2) {
        out << "    <exclude body1=\"hole_" << ha.row << "_" << ha.col << "\" body2=\"hole_"
            << hb.row << "_" << hb.col << "\"/>\n";
      }
    }
  }
  out << "  </contact>\n";
}

void WriteRobot(std::ostream& out, const Scene& scene) {
  const RobotConfig& r = scene.robot;
  const GripperConfig& g = scene.gripper;
  const double housing = 0.025;
  const double gripper_len = housing + g.pad_height;
  const double quill_len = std::max(0.01, r.tool_length - gripper_len);
  const double finger_travel = 0.5 * g.opening;
  const double phys_timestep = scene.physics.timestep;
  // the motor drives the left finger and the coupling the right one, so it pushes with twice
  // the force of one finger (gear 2); the two fingers' damping caps the free speed at the
  // closing speed, so the jaws close at that speed and each squeezes with the force when blocked
  const double finger_damping = g.force / g.closing_speed;
  out << "    <body name=\"scara_base\" pos=\"" << Vec(r.base_position) << "\" euler=\"0 0 "
      << Num(r.base_yaw) << "\">\n"
      << "      <geom class=\"robot\" type=\"cylinder\" size=\"0.06 " << Num(0.5 * r.column_height)
      << "\" pos=\"0 0 " << Num(0.5 * r.column_height)
      << "\"/>\n"
      // links are written in the parked pose with ref = park, so the model opens parked
      << "      <body name=\"scara_link1\" pos=\"0 0 " << Num(r.column_height) << "\" euler=\"0 0 "
      << Num(r.park_j1) << "\">\n"
      << "        <inertial pos=\"" << Num(0.5 * r.link1)
      << " 0 0.07\" mass=\"2\" diaginertia=\"0.002 0.02 0.02\"/>\n"
      << "        <joint name=\"scara_j1\" type=\"hinge\" axis=\"0 0 1\" limited=\"true\" range=\""
      << Num(-r.j1_limit) << " " << Num(r.j1_limit) << "\" ref=\"" << Num(r.park_j1)
      << "\" armature=\"0.5\" damping=\"" << Num(kServo[0].damping) << "\"/>\n"
      << "        <geom class=\"robot\" type=\"box\" size=\"" << Num(0.5 * r.link1 + 0.045)
      << " 0.045 0.025\" pos=\"" << Num(0.5 * r.link1) << " 0 0.07\"/>\n"
      << "        <body name=\"scara_link2\" pos=\"" << Num(r.link1) << " 0 0\" euler=\"0 0 "
      << Num(r.park_j2) << "\">\n"
      << "          <inertial pos=\"" << Num(0.5 * r.link2)
      << " 0 0.02\" mass=\"1.5\" diaginertia=\"0.001 0.01 0.01\"/>\n"
      << "          <joint name=\"scara_j2\" type=\"hinge\" axis=\"0 0 1\" limited=\"true\" "
         "range=\""
      << Num(-r.j2_limit) << " " << Num(r.j2_limit) << "\" ref=\"" << Num(r.park_j2)
      << "\" armature=\"0.2\" damping=\"" << Num(kServo[1].damping) << "\"/>\n"
      << "          <geom class=\"robot\" type=\"box\" size=\"" << Num(0.5 * r.link2 + 0.035)
      << " 0.035 0.02\" pos=\"" << Num(0.5 * r.link2) << " 0 0.02\"/>\n"
      << "          <body name=\"scara_quill\" pos=\"" << Num(r.link2) << " 0 0\">\n"
      << "            <joint name=\"scara_j3\" type=\"slide\" axis=\"0 0 -1\" limited=\"true\" "
         "range=\"0 "
      << Num(r.z_stroke) << "\" armature=\"0.5\" damping=\"" << Num(kServo[2].damping) << "\"/>\n"
      << "            <geom class=\"robot\" type=\"cylinder\" size=\"0.008 "
      << Num(0.5 * (quill_len + 0.1)) << "\" pos=\"0 0 " << Num(0.5 * (0.1 - quill_len))
      << "\" mass=\"0.4\"/>\n"
      << "            <body name=\"scara_wrist\" pos=\"0 0 " << Num(-quill_len) << "\" euler=\"0 0 "
      << Num(r.park_j4) << "\">\n"
      << "              <joint name=\"scara_j4\" type=\"hinge\" axis=\"0 0 1\" limited=\"true\" "
         "range=\""
      << Num(-r.j4_limit) << " " << Num(r.j4_limit) << "\" ref=\"" << Num(r.park_j4)
      << "\" armature=\"0.01\" damping=\"" << Num(kServo[3].damping) << "\"/>\n"
      << "              <geom class=\"robot\" type=\"box\" size=\""
      << Num(0.5 * g.opening + g.pad_thickness + 0.004) << " " << Num(0.5 * g.pad_width + 0.003)
      << " " << Num(0.5 * housing) << "\" pos=\"0 0 " << Num(-0.5 * housing)
      << "\" mass=\"0.15\"/>\n"
      << "              <site name=\"" << mjcf_names::kToolSite << "\" pos=\"0 0 "
      << Num(-housing - g.pad_height) << "\" size=\"0.002\" group=\"" << kGroupRobot << "\"/>\n";
  for (int side : {-1, 1}) {
    const char* name = side < 0 ? "finger_left" : "finger_right";
    out << "              <body name=\"" << name << "\" pos=\""
        << Num(side * (0.5 * g.opening + 0.5 * g.pad_thickness)) << " 0 "
        << Num(-housing - 0.5 * g.pad_height) << "\">\n"
        << "                <joint name=\"" << name << "\" type=\"slide\" axis=\"" << -side
        << " 0 0\" limited=\"true\" range=\"0 " << Num(finger_travel) << "\" solreflimit=\""
        << Num(2 * phys_timestep) << " 1\" armature=\"" << Num(kFingerArmature) << "\" damping=\""
        << Num(finger_damping) << "\"/>\n"
        << "                <geom name=\"pad_" << (side < 0 ? "left" : "right")
        << "\" class=\"pad\" type=\"box\" size=\"" << Num(0.5 * g.pad_thickness) << " "
        << Num(0.5 * g.pad_width) << " " << Num(0.5 * g.pad_height) << "\" mass=\"0.02\"/>\n"
        << "              </body>\n";
  }
  out << "            </body>\n          </body>\n        </body>\n      </body>\n    </body>\n";
}

// The model's opening: its name, the solver's options and buffer sizes, and the offscreen
// rendering's size, field of view, clipping planes and headlight.
void WriteHeader(std::ostream& out, const Scene& scene, const Layout& layout, bool stock) {
  const CameraConfig& cam = scene.camera;
  const PhysicsConfig& phys = scene.physics;
  const int n_parts = static_cast<int>(layout.parts.size());
  // MuJoCo 2.2.2 sizes its buffers from these and clears them at every reset; a part at rest
  // holds 2-6 contacts (about 7 on a box floor), so this leaves room for transients without
  // paying for njmax^2
  const int nconmax = (stock ? 12 : 6) * n_parts + 60;
  const int njmax = 3 * nconmax;
  // the Newton solver factorises a dense nv x nv Hessian: the stack it takes was measured at
  // 5.0 nv^2 numbers for 64, 256 and 400 parts (nv: 6 a part and 6 for the arm); a stack
  // linear in the parts overflowed past about 220 of them
  const long nv = 6L * n_parts + 6;
  const long nstack = 6 * nv * nv + 20L * njmax + 500000;
  out << "<mujoco model=\"traytwin\">\n"
      << "  <compiler angle=\"radian\"/>\n"
      << "  <option timestep=\"" << Num(phys.timestep)
      << "\" cone=\"elliptic\" impratio=\"10\" gravity=\"0 0 -9.81\">\n"
      << "    <flag multiccd=\"enable\"/>\n  </option>\n"
      << "  <size nconmax=\"" << nconmax << "\" njmax=\"" << njmax << "\" nstack=\"" << nstack
      << "\"/>\n"
      // extent 1 makes znear/zfar metres
      << "  <statistic extent=\"1\" center=\"" << Vec(layout.X_WT.translation()) << "\"/>\n"
      << "  <visual>\n"
      << "    <global offwidth=\"" << cam.width << "\" offheight=\"" << cam.height << "\" fovy=\""
      << Num(cam.fovy * 180 / kPi) << "\"/>\n"
      << "    <quality offsamples=\"0\" shadowsize=\"0\"/>\n"
      << "    <map znear=\"" << Num(cam.znear) << "\" zfar=\"" << Num(cam.zfar) << "\"/>\n"
      << "    <headlight ambient=\"" << Vec(Eigen::Vector3d::Constant(scene.lighting.ambient))
      << "\" diffuse=\"" << Vec(Eigen::Vector3d::Constant(scene.lighting.headlight))
      << "\" specular=\"0.1 0.1 0.1\"/>\n"
      << "  </visual>\n";
}

// The geom classes: the tray's collision and seat geoms, the visual-only ones, the arm's and
// the pads' (their friction and soft contact).
void WriteDefaults(std::ostream& out, const Scene& scene) {
  const PartConfig& part = scene.part;
  const PhysicsConfig& phys = scene.physics;
  out << "  <default>\n"
      << "    <geom solref=\"" << Num(phys.contact_timeconst) << " 1\" condim=\"3\"/>\n"
      << "    <default class=\"tray_collision\"><geom group=\"" << kGroupCollision
      << "\" rgba=\"0.3 0.6 0.3 0.5\" friction=\"" << Num(part.friction)
      << " 0.005 0.0001\"/></default>\n"
      << "    <default class=\"seat\"><geom group=\"" << kGroupTray
      << "\" material=\"tray\" friction=\"" << Num(part.friction) << " 0.005 0.0001\"/></default>\n"
      << "    <default class=\"visual\"><geom contype=\"0\" conaffinity=\"0\" group=\""
      << kGroupTray << "\"/></default>\n"
      << "    <default class=\"robot\"><geom contype=\"0\" conaffinity=\"0\" group=\""
      << kGroupRobot << "\" material=\"robot\"/></default>\n"
      << "    <default class=\"pad\"><geom group=\"" << kGroupRobot
      << "\" material=\"pad\" friction=\"" << Num(scene.gripper.friction)
      << " 0.005 0.0001\" condim=\"4\" solimp=\"" << Num(kPadImpedance[0]) << " "
      << Num(kPadImpedance[1]) << " " << Num(kPadImpedance[2]) << "\" solmix=\"" << Num(kPadSolmix)
      << "\"/></default>\n"
      << "  </default>\n";
}

// The materials, and the meshes of the tray (when drawn) and of a mesh part.
void WriteAssets(std::ostream& out, const Scene& scene, const PartGeometry& geometry,
                 const MjcfOptions& options) {
  const TrayConfig& tray = scene.tray;
  const PartConfig& part = scene.part;
  out << "  <asset>\n"
      << "    <material name=\"tray\" rgba=\"" << Rgba(tray.color)
      << "\" specular=\"0.2\" shininess=\"0.2\"/>\n"
      << "    <material name=\"part\" rgba=\"" << Rgba(part.color) << "\" specular=\""
      << Num(part.specular) << "\" shininess=\"0.5\"/>\n"
      << "    <material name=\"table\" rgba=\"0.32 0.33 0.35 1\" specular=\"0.1\"/>\n"
      << "    <material name=\"robot\" rgba=\"0.85 0.86 0.88 1\" specular=\"0.3\"/>\n"
      << "    <material name=\"pad\" rgba=\"0.2 0.25 0.3 1\"/>\n";
  if (options.tray_visual) out << MeshAsset("tray", BuildTrayMesh(tray));
  if (geometry.mesh) out << MeshAsset("part", *geometry.mesh);
  out << "  </asset>\n";
}

// A free body per part where the layout put it, and the static parts drawn without joints or
// contacts.
void WriteParts(std::ostream& out, const Scene& scene, const Layout& layout,
                const PartGeometry& geometry, const MjcfOptions& options) {
  const PartConfig& part = scene.part;
  const int n_parts = static_cast<int>(layout.parts.size());
  const std::string part_shape = geometry.mesh
                                     ? "type=\"mesh\" mesh=\"part\"/>\n"
                                     : "type=\"cylinder\" size=\"" + Num(layout.part.radius) + " " +
                                           Num(0.5 * layout.part.length) + "\"/>\n";
  if (!options.part_poses.empty() && options.part_poses.size() != layout.parts.size()) {
    throw std::invalid_argument("BuildMjcf: part_poses holds " +
                                std::to_string(options.part_poses.size()) + " poses for " +
                                std::to_string(n_parts) + " parts");
  }
  for (int k = 0; k < n_parts; ++k) {
    const Eigen::Isometry3d& X_WP =
        options.part_poses.empty() ? layout.parts[k].X_WP : options.part_poses[k];
    out << "    <body name=\"" << mjcf_names::kPartPrefix << k << "\" " << PoseAttrs(X_WP) << ">\n"
        << "      <freejoint/>\n"
        << "      <geom name=\"" << mjcf_names::kPartPrefix << k << "\" group=\"" << kGroupParts
        << "\" material=\"part\" mass=\"" << Num(part.mass) << "\" friction=\""
        << Num(part.friction) << " 0.005 0.0001\" " << part_shape << "    </body>\n";
  }
  for (const Eigen::Isometry3d& X : options.static_parts) {
    out << "    <geom class=\"visual\" group=\"" << kGroupParts << "\" material=\"part\" "
        << PoseAttrs(X) << " " << part_shape;
  }
}

// The colour camera and, for a stereo depth model, the IR imagers and the projector.
void WriteCameras(std::ostream& out, const Scene& scene, const Layout& layout) {
  const CameraConfig& cam = scene.camera;
  // MuJoCo cameras look along -z with y up: x = image right, y = image up
  const Eigen::Isometry3d X_WC = CameraPose(cam, layout.X_WT);
  const Eigen::Vector3d x_axis = X_WC.linear().col(0), y_up = -X_WC.linear().col(1);
  out << "    <camera name=\"" << mjcf_names::kCamera << "\" pos=\"" << Vec(X_WC.translation())
      << "\" xyaxes=\"" << Vec(x_axis) << " " << Vec(y_up) << "\" fovy=\""
      << Num(cam.fovy * 180 / kPi) << "\"/>\n";
  if (cam.depth_model == DepthModel::kStereo) {
    // the IR imagers and the projector share the colour camera's orientation and intrinsics,
    // on its x axis: the images come rectified, and a point's row is the same in all of them
    const StereoConfig& st = cam.stereo;
    const std::pair<const char*, double> views[] = {{mjcf_names::kIrLeft, 0.0},
                                                    {mjcf_names::kIrRight, st.baseline},
                                                    {mjcf_names::kProjector, st.projector_offset}};
    for (const auto& [name, x] : views) {
      out << "    <camera name=\"" << name << "\" pos=\""
          << Vec(X_WC.translation() + (x - st.color_offset) * x_axis) << "\" xyaxes=\""
          << Vec(x_axis) << " " << Vec(y_up) << "\" fovy=\"" << Num(cam.fovy * 180 / kPi)
          << "\"/>\n";
    }
  }
}

// The fingers' coupling, the arm's servos and the gripper's motor, the parked start state, and
// the model's end.
void WriteControls(std::ostream& out, const Scene& scene, bool stock) {
  const PhysicsConfig& phys = scene.physics;
  const RobotConfig& r = scene.robot;
  const double park[4] = {r.park_j1, r.park_j2, 0, r.park_j4};
  out << "  <equality>\n    <joint joint1=\"finger_right\" joint2=\"finger_left\" polycoef=\"0 1 0 "
         "0 0\" solref=\""
      << Num(2 * phys.timestep) << " 1\"/>\n"
      << "  </equality>\n"
      << "  <actuator>\n";
  for (int j = 0; j < 4; ++j) {
    const double kp = kServo[j].kp;
    if (stock) {  // force = kp (park + ctrl - q): ctrl is the target's offset from park
      out << "    <general name=\"" << mjcf_names::kArmActuators[j] << "\" joint=\""
          << mjcf_names::kJoints[j] << "\" gainprm=\"" << Num(kp) << "\" biastype=\"affine\" "
          << "biasprm=\"" << Num(kp * park[j]) << " " << Num(-kp) << " 0\"/>\n";
    } else {
      out << "    <position name=\"" << mjcf_names::kArmActuators[j] << "\" joint=\""
          << mjcf_names::kJoints[j] << "\" kp=\"" << Num(kp) << "\"/>\n";
    }
  }
  out << "    <motor name=\"" << mjcf_names::kGripActuator
      << "\" joint=\"finger_left\" gear=\"2\" ctrllimited=\"true\" ctrlrange=\""
      << Num(-scene.gripper.force) << " " << Num(scene.gripper.force) << "\"/>\n"
      << "  </actuator>\n";
  // the start state: the parts' bodies are written where the layout put them and every arm
  // joint's ref is its parked angle, so qpos0 is that state and the key only adds the controls
  // (a key's qpos lists 7 numbers a part, and MuJoCo 2.2.2's XML reader refuses an attribute
  // of over 1000 numbers: a tray of 143 parts would not load)
  out << "  <keyframe>\n";
  if (stock) out << "    <key name=\"" << mjcf_names::kSettledKey << "\"/>\n";
  out << "    <key name=\"" << mjcf_names::kParkKey << "\" ctrl=\"";
  for (double q : park) out << Num(stock ? 0.0 : q) << " ";
  out << Num(-scene.gripper.force) << "\"/>\n"
      << "  </keyframe>\n"
      << "</mujoco>\n";
}

}  // namespace

std::string BuildMjcf(const Scene& scene, const Layout& layout, const PartGeometry& geometry,
                      const MjcfOptions& options) {
  const TrayConfig& tray = scene.tray;
  std::ostringstream out;
  WriteHeader(out, scene, layout, options.stock_mujoco);
  WriteDefaults(out, scene);
  WriteAssets(out, scene, geometry, options);

  out << "  <worldbody>\n"
      << "    <light name=\"overhead\" directional=\"true\" pos=\"0 0 2\" dir=\"0.2 0.3 -1\" "
         "diffuse=\""
      << Vec(Eigen::Vector3d::Constant(scene.lighting.diffuse))
      << "\" specular=\"0.2 0.2 0.2\" castshadow=\"false\"/>\n";
  const Eigen::Isometry3d X_WT = layout.X_WT;
  if (options.tray_visual) {
    const Eigen::Vector3d table_top = layout.X_WT * Eigen::Vector3d(0, 0, -tray.thickness);
    out << "    <geom name=\"table\" class=\"visual\" type=\"box\" size=\"2 2 0.01\" pos=\""
        << Vec(table_top - Eigen::Vector3d(0, 0, 0.0101)) << "\" material=\"table\"/>\n"
        << "    <geom name=\"tray\" class=\"visual\" type=\"mesh\" mesh=\"tray\" material=\"tray\" "
        << PoseAttrs(X_WT) << "/>\n";
  }

  // every hole floor lies in one plane: an analytic plane contact for each part standing in one
  if (!options.stock_mujoco) {
    const Eigen::Vector2d half = TrayHalfExtents(tray);
    out << "    <body name=\"tray_floor\" " << PoseAttrs(X_WT) << ">\n"
        << "      <geom name=\"hole_floor\" class=\"tray_collision\" type=\"plane\" size=\""
        << Num(half.x()) << " " << Num(half.y()) << " 0.001\" pos=\"0 0 " << Num(-layout.hole.depth)
        << "\"/>\n    </body>\n";
  }
  for (const HolePlacement& hole : layout.holes) {
    WriteHoleBody(out, scene, layout, hole, options.stock_mujoco);
  }
  WriteParts(out, scene, layout, geometry, options);
  WriteCameras(out, scene, layout);
  WriteRobot(out, scene);
  out << "  </worldbody>\n";

  WriteExcludes(out, layout);
  WriteControls(out, scene, options.stock_mujoco);
  return out.str();
}

}  // namespace traytwin::sim

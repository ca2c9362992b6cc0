#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "control/scara_model.h"
#include "sim/cell.h"
#include "sim/mjcf_builder.h"
#include "sim/mjcf_export.h"
#include "sim/mujoco_runtime.h"
#include "sim/tray_mesh.h"
#include "tests/sim/test_scenes.h"

namespace traytwin::sim {
namespace {

namespace fs = std::filesystem;

TEST(Mjcf, ExportedFileLoadsWithMujocosOwnLoader) {
  const Cell cell(LoadScene(test_scenes::SceneFile("default.yaml")));
  const fs::path path = fs::temp_directory_path() / "traytwin_mjcf_test.xml";
  std::ofstream(path) << cell.mjcf();
  char error[1000] = "";
  mjModel* m = mj_loadXML(path.c_str(), nullptr, error, sizeof error);
  ASSERT_NE(m, nullptr) << error;
  EXPECT_EQ(m->nbody, cell.model()->nbody);
  EXPECT_EQ(m->ngeom, cell.model()->ngeom);
  EXPECT_EQ(m->nkey, 1);
  mj_deleteModel(m);
  EXPECT_TRUE(TakeMujocoWarnings().empty());
}

// a keyframe listing every part's pose passed MuJoCo 2.2.2's limit of 1000 numbers an
// attribute at 143 parts
TEST(Mjcf, ATrayOf144PartsStartsWithEveryPartWhereTheLayoutPutsIt) {
  Cell cell(LoadSceneText("tray: {rows: 12, cols: 12, pitch_mm: 20}\n", "t.yaml"));
  ASSERT_EQ(cell.num_parts(), 144);
  cell.Reset();
  for (int k = 0; k < cell.num_parts(); ++k) {
    const Eigen::Isometry3d& X = cell.layout().parts[k].X_WP;
    EXPECT_LT((cell.PartPose(k).translation() - X.translation()).norm(), 1e-9) << k;
    // the file's 9 significant digits
    EXPECT_LT(Eigen::AngleAxisd(cell.PartPose(k).linear().transpose() * X.linear()).angle(), 1e-8)
        << k;
  }
  const Eigen::Isometry3d X_W0 = cell.PartPose(0);
  cell.Settle();
  cell.Reset();
  EXPECT_LT((cell.PartPose(0).translation() - X_W0.translation()).norm(), 1e-12);
  EXPECT_TRUE(TakeMujocoWarnings().empty());
}

// the file for stock MuJoCo (scripts/stock_mujoco_check.sh steps it there) opens where
// traytwin's parts came to rest, with no plane under them and the arm held parked at ctrl 0
TEST(Mjcf, StockExportStartsSettledWithTheArmHeldParkedAtZeroControl) {
  const StockMjcf file = ExportStockMjcf(LoadScene(test_scenes::SceneFile("default.yaml")));
  ASSERT_TRUE(file.settle.all_in_hole);
  ASSERT_EQ(file.part_poses.size(), 64u);
  const ModelPtr model = LoadModelFromXml(file.xml);
  const mjModel* m = model.get();
  const int keys[2] = {RequireId(m, mjOBJ_KEY, mjcf_names::kSettledKey),
                       RequireId(m, mjOBJ_KEY, mjcf_names::kParkKey)};
  for (int k = 0; k < 64; ++k) {
    const int body = RequireId(m, mjOBJ_BODY, mjcf_names::kPartPrefix + std::to_string(k));
    const int adr = m->jnt_qposadr[m->body_jntadr[body]];
    const Eigen::Isometry3d& X = file.part_poses[k];
    for (int key : keys) {
      const mjtNum* q = m->key_qpos + key * m->nq + adr;
      EXPECT_LT((Eigen::Vector3d(q[0], q[1], q[2]) - X.translation()).norm(), 1e-9) << k;
      const Eigen::Quaterniond quat(q[3], q[4], q[5], q[6]);
      // the file's 9 significant digits
      EXPECT_LT(quat.angularDistance(Eigen::Quaterniond(X.linear())), 1e-8) << k;
    }
  }
  for (int g = 0; g < m->ngeom; ++g) {
    if (m->geom_type[g] != mjGEOM_PLANE) continue;
    EXPECT_EQ(m->geom_contype[g] | m->geom_conaffinity[g], 0) << "a plane that collides: " << g;
  }
  // a second of stepping at ctrl 0 from `settled`: the arm stays parked (J3 sags under gravity
  // by what its servo's stiffness allows)
  const DataPtr data = MakeData(m);
  mjData* d = data.get();
  mj_resetDataKeyframe(m, d, keys[0]);
  while (d->time < 1.0) mj_step(m, d);
  const RobotConfig& r = LoadScene(test_scenes::SceneFile("default.yaml")).robot;
  const double park[4] = {r.park_j1, r.park_j2, 0, r.park_j4};
  for (int j = 0; j < 4; ++j) {
    const double q = d->qpos[m->jnt_qposadr[RequireId(m, mjOBJ_JOINT, mjcf_names::kJoints[j])]];
    EXPECT_NEAR(q, park[j], j == 2 ? 1e-3 : 1e-4) << mjcf_names::kJoints[j];
  }
  EXPECT_TRUE(TakeMujocoWarnings().empty());
}

TEST(Mjcf, RefusesStartPosesThatDoNotMatchTheParts) {
  const Cell cell(LoadScene(test_scenes::SceneFile("default.yaml")));
  MjcfOptions options;
  options.part_poses.assign(3, Eigen::Isometry3d::Identity());
  EXPECT_THROW(
      {
        try {
          BuildMjcf(cell.scene(), cell.layout(), cell.part_geometry(), options);
        } catch (const std::invalid_argument& e) {
          EXPECT_STREQ(e.what(), "BuildMjcf: part_poses holds 3 poses for 64 parts");
          throw;
        }
      },
      std::invalid_argument);
}

TEST(Mjcf, ArmReachesEveryHoleWhereTheKinematicsSays) {
  Cell cell(LoadScene(test_scenes::SceneFile("default.yaml")));
  const control::ScaraModel scara = ScaraModelOf(cell.scene());
  const mjModel* m = cell.model();
  mjData* d = cell.data();
  const int tool = RequireId(m, mjOBJ_SITE, mjcf_names::kToolSite);
  const int wrist = RequireId(m, mjOBJ_BODY, "scara_wrist");
  int joints[4];
  for (int j = 0; j < 4; ++j)
    joints[j] = m->jnt_qposadr[RequireId(m, mjOBJ_JOINT, mjcf_names::kJoints[j])];
  const double grasp_z = cell.layout().part.length - cell.layout().hole.depth - 0.006;
  double yaw = 0.0;
  for (const HolePlacement& h : cell.layout().holes) {
    control::ToolPose target;
    target.p_W = h.X_WH.translation() + Eigen::Vector3d(0, 0, grasp_z);
    target.yaw = (yaw += 0.7);
    const control::IkResult ik = control::InverseKinematics(scara, target);
    ASSERT_TRUE(ik.ok) << "hole [" << h.row << ", " << h.col << "]: " << ik.reason;
    const double q[4] = {ik.q.j1, ik.q.j2, ik.q.j3, ik.q.j4};
    for (int j = 0; j < 4; ++j) d->qpos[joints[j]] = q[j];
    mj_forward(m, d);
    const Eigen::Vector3d p(d->site_xpos[3 * tool], d->site_xpos[3 * tool + 1],
                            d->site_xpos[3 * tool + 2]);
    EXPECT_LT((p - target.p_W).norm(), 1e-9) << "hole [" << h.row << ", " << h.col << "]";
    const double gripper_x_yaw = std::atan2(d->xmat[9 * wrist + 3], d->xmat[9 * wrist]);
    EXPECT_LT(std::fabs(control::WrapAngle(gripper_x_yaw - target.yaw)), 1e-9);
  }
}

TEST(Mjcf, ParkedArmKeepsClearOfTheTray) {
  Cell cell(LoadScene(test_scenes::SceneFile("default.yaml")));
  const mjModel* m = cell.model();
  const mjData* d = cell.data();
  const Eigen::Vector2d half = TrayHalfExtents(cell.scene().tray);
  const Eigen::Isometry3d X_TW = cell.layout().X_WT.inverse();
  const int base = RequireId(m, mjOBJ_BODY, "scara_base");
  for (int g = 0; g < m->ngeom; ++g) {
    int b = m->geom_bodyid[g];
    while (b != 0 && b != base) b = m->body_parentid[b];
    if (b != base) continue;  // not a robot geom
    const Eigen::Vector3d p_T = X_TW * Eigen::Vector3d(d->geom_xpos[3 * g], d->geom_xpos[3 * g + 1],
                                                       d->geom_xpos[3 * g + 2]);
    const double r = m->geom_rbound[g];
    const bool over_tray = std::fabs(p_T.x()) < half.x() + r && std::fabs(p_T.y()) < half.y() + r;
    EXPECT_FALSE(over_tray) << mj_id2name(m, mjOBJ_BODY, m->geom_bodyid[g]) << " is over the tray";
  }
}

TEST(Mjcf, TrayMeshIsClosedWithOutwardFaces) {
  const TrayConfig tray;
  const TriangleMesh mesh = BuildTrayMesh(tray);
  const Eigen::Vector2d half = TrayHalfExtents(tray);
  const double block = 4 * half.x() * half.y() * tray.thickness;
  // each hole is a 48-gon inscribed in its circle
  const double polygon = 24 * std::pow(tray.hole_diameter / 2, 2) * std::sin(2 * M_PI / 48);
  const double holes = tray.rows * tray.cols * polygon * tray.hole_depth;
  EXPECT_NEAR(mesh.Volume(), block - holes, 1e-12);
}

TEST(MujocoRuntime, ErrorsThrowInsteadOfWaitingForEnter) {
  EXPECT_THROW(LoadModelFromXml("<mujoco><worldbody><geom type='nosuch'/></worldbody></mujoco>"),
               MujocoError);
  InstallMujocoHandlers();
  EXPECT_THROW(mju_error("a test error"), MujocoError);
  mju_warning("a test warning");
  const auto warnings = TakeMujocoWarnings();
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0], "a test warning");
  EXPECT_FALSE(fs::exists("MUJOCO_LOG.TXT"));
}

}  // namespace
}  // namespace traytwin::sim

#include "sim/settle.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/units.h"
#include "sim/cell.h"
#include "sim/mjcf_builder.h"
#include "sim/mujoco_runtime.h"
#include "tests/sim/test_scenes.h"

namespace traytwin::sim {
namespace {

// The default tray, settled; built once per test.
class SettledDefaultTray : public ::testing::Test {
 protected:
  void SetUp() override {
    cell_ = std::make_unique<Cell>(LoadScene(test_scenes::SceneFile("default.yaml")));
    report_ = cell_->Settle();
    EXPECT_TRUE(report_.warnings.empty()) << report_.warnings.front();
    EXPECT_TRUE(TakeMujocoWarnings().empty());
  }
  std::unique_ptr<Cell> cell_;
  SettleReport report_;
};

TEST_F(SettledDefaultTray, EveryPartComesToRestInItsHole) {
  EXPECT_TRUE(report_.all_at_rest);
  EXPECT_TRUE(report_.all_in_hole);
  ASSERT_EQ(report_.parts.size(), 64u);
  for (const PartSettle& p : report_.parts) EXPECT_EQ(p.problem, "");
  EXPECT_LT(report_.sim_time, 1.0);
}

TEST_F(SettledDefaultTray, TiltedPartsKeepTheirDrawnTiltAndUprightOnesStandUpright) {
  int tilted = 0;
  for (int k = 0; k < cell_->num_parts(); ++k) {
    const PartPlacement& p = cell_->layout().parts[k];
    SCOPED_TRACE(::testing::Message() << "part at [" << p.row << ", " << p.col << "]");
    if (p.tilted) {
      ++tilted;
      EXPECT_NEAR(report_.parts[k].tilt, p.requested_tilt, 0.5 * kRadPerDeg);
    } else {
      EXPECT_LT(report_.parts[k].tilt, 0.2 * kRadPerDeg);
    }
  }
  EXPECT_EQ(tilted, 32);  // tilt.fraction 0.5 of 64
}

TEST_F(SettledDefaultTray, SettledTiltsSpreadOverTheRequestedRange) {
  const TiltConfig& range = cell_->scene().tilt;
  double lo = 1e9, hi = 0;
  for (int k = 0; k < cell_->num_parts(); ++k) {
    if (!cell_->layout().parts[k].tilted) continue;
    lo = std::min(lo, report_.parts[k].tilt);
    hi = std::max(hi, report_.parts[k].tilt);
  }
  // 32 draws from [1, 12] deg leave no gap over 1.5 deg at either end (p > 0.99)
  EXPECT_LT(lo, range.min + 1.5 * kRadPerDeg);
  EXPECT_GT(hi, range.max - 1.5 * kRadPerDeg);
  EXPECT_GE(hi, 10 * kRadPerDeg);  // the default scene spans 0 to at least 10 deg
}

TEST_F(SettledDefaultTray, NothingMovesAfterSettling) {
  std::vector<Eigen::Isometry3d> before;
  for (int k = 0; k < cell_->num_parts(); ++k) before.push_back(cell_->PartPose(k));
  const mjModel* m = cell_->model();
  for (int i = 0; i < static_cast<int>(1.0 / m->opt.timestep); ++i) mj_step(m, cell_->data());
  mj_forward(m, cell_->data());
  for (int k = 0; k < cell_->num_parts(); ++k) {
    const Eigen::Isometry3d X = cell_->PartPose(k);
    EXPECT_LT((X.translation() - before[k].translation()).norm(), 0.05e-3);  // 0.05 mm in 1 s
    EXPECT_LT(Eigen::AngleAxisd(X.linear() * before[k].linear().transpose()).angle(),
              0.1 * kRadPerDeg);
  }
}

TEST_F(SettledDefaultTray, SeatsReallyHoldTheTilts) {
  // take the seats away: leaning parts below atan(d/L) = 18 deg must right themselves, so it
  // is the seat geometry, not a frozen pose, that held them
  mjModel* m = cell_->mutable_model();
  for (int g = 0; g < m->ngeom; ++g) {
    const char* name = mj_id2name(m, mjOBJ_GEOM, g);
    if (name && std::string(name).rfind("seat_", 0) == 0)
      m->geom_contype[g] = m->geom_conaffinity[g] = 0;
  }
  for (int i = 0; i < static_cast<int>(1.5 / m->opt.timestep); ++i) mj_step(m, cell_->data());
  mj_forward(m, cell_->data());
  for (int k = 0; k < cell_->num_parts(); ++k) {
    const PartPlacement& p = cell_->layout().parts[k];
    if (!p.tilted || p.requested_tilt < 4 * kRadPerDeg) continue;
    const PartSettle s = InspectPart(cell_->data(), cell_->part_joint(k), cell_->layout(), k);
    EXPECT_LT(s.tilt, 1.0 * kRadPerDeg) << "part at [" << p.row << ", " << p.col << "] drawn at "
                                        << p.requested_tilt / kRadPerDeg << " deg";
  }
}

TEST(Settle, SameSceneAndSeedGiveTheSamePoses) {
  const Scene scene = LoadScene(test_scenes::SceneFile("default.yaml"));
  Cell a(scene), b(scene);
  a.Settle();
  b.Settle();
  for (int k = 0; k < a.num_parts(); ++k) {
    EXPECT_EQ(a.PartPose(k).matrix(), b.PartPose(k).matrix()) << "part " << k;
  }
  Scene other = scene;
  other.seed = 2;
  Cell c(other);
  EXPECT_NE(c.layout().parts[0].X_WP.matrix(), a.layout().parts[0].X_WP.matrix());
}

TEST(Settle, EverySceneLoadsAndSettles) {
  for (const std::string& file : test_scenes::AllSceneFiles()) {
    SCOPED_TRACE(file);
    Cell cell(LoadScene(file));
    const SettleReport r = cell.Settle();
    EXPECT_TRUE(r.all_at_rest);
    EXPECT_TRUE(r.all_in_hole);
    EXPECT_TRUE(r.warnings.empty());
    for (size_t k = 0; k < r.parts.size(); ++k) {
      if (!cell.layout().parts[k].tilted) continue;
      EXPECT_NEAR(r.parts[k].tilt, cell.layout().parts[k].requested_tilt, 1.0 * kRadPerDeg)
          << "part " << k;
    }
  }
}

TEST(Settle, ReportsPartsThatCannotSettleInTime) {
  Scene scene = LoadScene(test_scenes::SceneFile("default.yaml"));
  // one rest window and no more (the shortest settling the scene allows): the tilted parts,
  // still falling into their holes at the start, cannot have been at rest for all of it
  scene.physics.settle_max = scene.physics.settle_hold;
  Cell cell(scene);
  const SettleReport r = cell.Settle();
  EXPECT_FALSE(r.all_at_rest);
  EXPECT_NE(r.parts[0].problem.find("still moving after"), std::string::npos) << r.parts[0].problem;
}

}  // namespace
}  // namespace traytwin::sim

#include "sim/pick.h"

#include <gtest/gtest.h>

#include <cmath>

#include "sim/geometric_scorer.h"
#include "sim/mujoco_runtime.h"
#include "tests/sim/pick_helpers.h"
#include "tests/sim/test_scenes.h"

namespace traytwin::sim {
namespace {

using test_picks::PlanFromPark;
using test_picks::TrueClosing;
using test_picks::TrueGrasp;

// The default tray, settled, and an upright part with neighbours on every side.
class PickOnDefaultTray : public ::testing::Test {
 protected:
  void SetUp() override {
    cell_ = std::make_unique<Cell>(LoadScene(test_scenes::SceneFile("default.yaml")));
    cell_->Settle();
    for (int k = 0; k < cell_->num_parts(); ++k) {
      const PartPlacement& p = cell_->layout().parts[k];
      if (!p.tilted && p.row > 0 && p.row < 7 && p.col > 0 && p.col < 7) {
        k_ = k;
        break;
      }
    }
    ASSERT_GE(k_, 0);
    picker_ = std::make_unique<PickSimulator>(cell_.get());
    start_ = cell_->PartPose(k_);
  }
  std::unique_ptr<Cell> cell_;
  std::unique_ptr<PickSimulator> picker_;
  int k_ = -1;
  Eigen::Isometry3d start_;
};

TEST_F(PickOnDefaultTray, AnUprightPartGraspedAtItsTruePoseIsPicked) {
  const control::PickPlan plan = PlanFromPark(*cell_, TrueGrasp(*cell_, *picker_, k_));
  ASSERT_TRUE(plan.ok) << plan.reason;
  const PickOutcome out = picker_->Execute(k_, plan);
  EXPECT_TRUE(out.success) << FailureName(out.failure) << ": " << out.detail;
  EXPECT_EQ(out.failure, PickFailure::kNone);
  const control::PickOptions& o = cell_->scene().pick;
  EXPECT_GE(out.lift, o.success_margin);
  EXPECT_LT(out.slip, o.max_slip);
  // the pads stop on the part: their gap is its diameter, less what the soft contacts yield
  // (under 0.3 mm a side)
  EXPECT_LT(out.grip_width, 2 * cell_->layout().part.radius);
  EXPECT_GT(out.grip_width, 2 * cell_->layout().part.radius - 0.6e-3);
  // the jaws went down beside the part, not onto anything
  EXPECT_LT(out.landing_force, o.landing_force);
  // the neighbours were live and stayed in their holes
  EXPECT_GE(out.live_parts, 9);
  EXPECT_TRUE(out.knocked_out.empty());
  EXPECT_TRUE(picker_->removed(k_));
  EXPECT_TRUE(TakeMujocoWarnings().empty());
}

TEST_F(PickOnDefaultTray, AGraspTenMillimetresOffAlongTheJawsLandsAJawOnThePart) {
  const Eigen::Vector3d off = 0.010 * TrueClosing(*cell_, k_);
  const control::PickPlan plan = PlanFromPark(*cell_, TrueGrasp(*cell_, *picker_, k_, off));
  ASSERT_TRUE(plan.ok) << plan.reason;
  const PickOutcome out = picker_->Execute(k_, plan);
  EXPECT_FALSE(out.success);
  EXPECT_EQ(out.failure, PickFailure::kJawOnPart) << FailureName(out.failure) << ": " << out.detail;
  EXPECT_GT(out.landing_force, cell_->scene().pick.landing_force);
  // the part is still in its hole, near where it stood
  EXPECT_FALSE(picker_->removed(k_));
  EXPECT_LT((cell_->PartPose(k_).translation() - start_.translation()).norm(), 2e-3);
}

TEST_F(PickOnDefaultTray, AGraspTenMillimetresOffAcrossTheJawsClosesOnNothing) {
  const Eigen::Vector3d across = Eigen::Vector3d::UnitZ().cross(TrueClosing(*cell_, k_));
  const control::PickPlan plan =
      PlanFromPark(*cell_, TrueGrasp(*cell_, *picker_, k_, 0.010 * across));
  ASSERT_TRUE(plan.ok) << plan.reason;
  const PickOutcome out = picker_->Execute(k_, plan);
  EXPECT_FALSE(out.success);
  EXPECT_EQ(out.failure, PickFailure::kMissed) << FailureName(out.failure) << ": " << out.detail;
  EXPECT_LT(out.grip_width, 0.5e-3);
  EXPECT_FALSE(picker_->removed(k_));
}

TEST_F(PickOnDefaultTray, TheGeometricScorerNamesTheSameOutcomes) {
  const Eigen::Vector3d closing = TrueClosing(*cell_, k_);
  const Eigen::Vector3d across = Eigen::Vector3d::UnitZ().cross(closing);
  const struct {
    Eigen::Vector3d offset;
    PickFailure expected;
  } cases[] = {{Eigen::Vector3d::Zero(), PickFailure::kNone},
               {0.010 * closing, PickFailure::kJawOnPart},
               {0.010 * across, PickFailure::kMissed}};
  for (const auto& c : cases) {
    const control::PickPlan plan = PlanFromPark(*cell_, TrueGrasp(*cell_, *picker_, k_, c.offset));
    ASSERT_TRUE(plan.ok) << plan.reason;
    const PickOutcome out = ScoreGeometric(GeometricPickOf(*cell_, *picker_, k_, plan));
    EXPECT_EQ(out.failure, c.expected) << FailureName(out.failure) << ": " << out.detail;
    EXPECT_EQ(out.success, c.expected == PickFailure::kNone);
  }
  // scoring changes nothing in the cell
  EXPECT_FALSE(picker_->removed(k_));
  EXPECT_LT((cell_->PartPose(k_).translation() - start_.translation()).norm(), 1e-12);
}

TEST_F(PickOnDefaultTray, AnUnreachableOrEmptyPlanIsRefusedWithoutTouchingTheCell) {
  control::PickPlan empty;
  empty.reason = "at the grasp: out of reach";
  const PickOutcome out = picker_->Execute(k_, empty);
  EXPECT_FALSE(out.success);
  EXPECT_EQ(out.failure, PickFailure::kUnreachable);
  EXPECT_LT((cell_->PartPose(k_).translation() - start_.translation()).norm(), 1e-12);
}

}  // namespace
}  // namespace traytwin::sim

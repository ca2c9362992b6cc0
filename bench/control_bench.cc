// traytwin_control_bench: what planning one pick costs, and the share of it that checks the
// plan's inputs (PlanPick validates the arm, its limits, the options and the gripper on every
// call, README "Options checked in code").
//
//   build/bench/traytwin_control_bench

#include <benchmark/benchmark.h>

#include <stdexcept>

#include "control/pick_plan.h"
#include "control/scara_model.h"

namespace traytwin::control {
namespace {

// A pick in the default cell's tray: the arm at rest over the tray's centre, a part 40 mm off it.
struct PickInputs {
  ScaraModel model;
  JointLimits limits;
  PickOptions options;
  PickCell cell;
  PickTarget target;
  JointPosition from;

  PickInputs() {
    from = {0.6, 1.2, 0, 0};
    const ToolPose rest = ForwardKinematics(model, from);
    cell.tray_top_z = rest.p_W.z() - model.z_stroke + 0.05;
    cell.highest_top_z = cell.tray_top_z + 0.015;
    cell.closing_speed = 0.05;
    target.grasp_W = rest.p_W + Eigen::Vector3d(0.04, 0, 0);
    target.grasp_W.z() = cell.tray_top_z + 0.009;
    target.yaw = 0.3;
    if (!PlanPick(model, limits, options, cell, target, from).ok)
      throw std::logic_error("control_bench: the benchmark's pick cannot be planned");
  }
};

void BM_PlanPick(benchmark::State& state) {
  const PickInputs in;
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        PlanPick(in.model, in.limits, in.options, in.cell, in.target, in.from));
  }
}
BENCHMARK(BM_PlanPick)->Unit(benchmark::kMicrosecond);

// The checks PlanPick makes of its inputs before planning, alone.
void BM_ValidatePickInputs(benchmark::State& state) {
  const PickInputs in;
  for (auto _ : state) {
    benchmark::DoNotOptimize(in.model.Validate());
    benchmark::DoNotOptimize(in.limits.Validate());
    benchmark::DoNotOptimize(in.options.Validate());
    benchmark::DoNotOptimize(in.cell.gripper.Validate());
  }
}
BENCHMARK(BM_ValidatePickInputs)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace traytwin::control

BENCHMARK_MAIN();

#include "sim/tray_run.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include "common/errors.h"
#include "common/input_checks.h"
#include "io/poses_io.h"
#include "perception/cell_thresholds.h"
#include "perception/model_cloud.h"
#include "sim/geometric_scorer.h"

namespace traytwin::sim {
namespace {

double Since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Whether, with the true poses, one of the grasp search's closing directions, at any of its
// heights, would have kept the pads clear of every neighbour of part k (the parts still in the
// cell) and fit it between the jaws: what tells a pad on a neighbour that perception could have
// avoided from one that the layout forces.
bool ClearYawExisted(const Cell& cell, const PickSimulator& picker, int k) {
  const Scene& scene = cell.scene();
  const double half = 0.5 * cell.layout().part.length;
  perception::GraspObstacles truth;
  for (int j = 0; j < cell.num_parts(); ++j) {
    if (j == k || picker.removed(j)) continue;
    const Eigen::Isometry3d X = cell.PartPose(j);
    truth.parts.push_back({X * Eigen::Vector3d(0, 0, -half), X * Eigen::Vector3d(0, 0, half),
                           cell.layout().part.radius, 0.0});
  }
  const Eigen::Matrix3d R_WT = cell.layout().X_WT.linear();
  const perception::JawNeed landing = [](const Eigen::Vector3d&, const Eigen::Vector3d&) {
    return perception::kPadLandingTolerance;
  };
  // the search, also where the scene plans with the rule's yaw alone
  perception::GraspOptions search = scene.perception.grasp;
  search.yaw_candidates =
      std::max(search.yaw_candidates, perception::GraspOptions{}.yaw_candidates);
  const perception::GraspChoice choice = perception::ChooseGrasp(
      cell.PartPose(k), {cell.layout().part.radius, cell.layout().part.length},
      GripperShapeOf(scene), R_WT.col(2), R_WT * Eigen::Vector3d(1, 1, 0).normalized(), search,
      landing, [](const Eigen::Vector3d&) { return 0.0; }, truth, {});
  return choice.feasible;
}

// What perception said of the part `pr` stands for, and how far its pose was off.
void TakePerception(const perception::PartResult& r, const io::Evaluation& scored, PartRun* pr) {
  pr->perception_status = perception::StatusName(r.status);
  pr->perception_reason = r.reason;
  pr->points = r.points;
  pr->posed = r.status == perception::PartStatus::kOk;
  pr->grasp_depth_below_top = r.grasp.depth_below_top;
  pr->grasp_error = pr->axis_error = 0;
  for (const io::PartError& e : scored.parts) {
    if (e.hole == pr->hole && e.posed) {
      pr->grasp_error = e.grasp_error;
      pr->axis_error = e.axis_error;
    }
  }
}

}  // namespace

const char* ScorerName(Scorer scorer) {
  return scorer == Scorer::kPhysics ? "physics" : "geometric";
}

Scorer ParseScorer(const std::string& name, const std::string& file, int line,
                   const std::string& key) {
  for (Scorer s : {Scorer::kPhysics, Scorer::kGeometric}) {
    if (name == ScorerName(s)) return s;
  }
  throw InputError(file, line, key, "'" + Excerpt(name) + "' is not one of: physics, geometric");
}

control::PickCell PickCellOf(const Scene& scene, const Layout& layout) {
  control::PickCell c;
  c.tray_top_z = layout.X_WT.translation().z();
  c.highest_top_z = c.tray_top_z - layout.hole.depth + layout.part.length;
  c.gripper = scene.gripper;
  c.closing_speed = scene.gripper.closing_speed;
  return c;
}

std::vector<int> PickOrder(const Scene& scene, const Layout& layout) {
  const int rows = scene.tray.rows, cols = scene.tray.cols;
  const Eigen::Vector2d drop = scene.pick.dropoff.head<2>();
  auto Distance = [&](int r, int c) {
    return (layout.holes[r * cols + c].X_WH.translation().head<2>() - drop).norm();
  };
  std::vector<int> row_order(rows);
  std::iota(row_order.begin(), row_order.end(), 0);
  std::stable_sort(row_order.begin(), row_order.end(),
                   [&](int a, int b) { return Distance(a, cols / 2) < Distance(b, cols / 2); });
  // the first row starts at its end nearer the drop-off; each next row comes back
  bool forward = Distance(row_order.front(), 0) <= Distance(row_order.front(), cols - 1);
  std::vector<int> order;
  for (int r : row_order) {
    for (int i = 0; i < cols; ++i) order.push_back(r * cols + (forward ? i : cols - 1 - i));
    forward = !forward;
  }
  return order;
}

RunReport RunTray(Cell& cell, Renderer& renderer, const RunOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const Scene& scene = cell.scene();
  const Layout& layout = cell.layout();
  const PartGeometry& geometry = cell.part_geometry();
  RunReport rep;
  rep.scorer = options.scorer;

  auto t = std::chrono::steady_clock::now();
  rep.settle = cell.Settle();
  rep.settle_wall = Since(t);

  t = std::chrono::steady_clock::now();
  rep.capture = CaptureFrame(cell, renderer, &rep.settle, true);
  rep.capture_wall = Since(t);

  // perception, on the frame alone (the ground truth only feeds the oracle detector, if chosen)
  t = std::chrono::steady_clock::now();
  perception::PartModel part_model;
  part_model.shape = {geometry.dims.radius, geometry.dims.length};
  part_model.mesh = geometry.mesh;
  const GripperShape gripper = GripperShapeOf(scene);
  const uint64_t seed = static_cast<uint64_t>(scene.seed);
  const perception::Pipeline pipeline(PerceptionOptionsOf(scene), part_model, gripper, seed);
  const auto detector = perception::MakeDetector(scene.perception.detector, part_model.shape,
                                                 rep.capture.tray, &rep.capture.truth, seed);
  const control::ScaraModel scara = ScaraModelOf(scene);
  const perception::ReachCheck reach = [&](const Eigen::Vector3d& grasp_W, double yaw) {
    return control::GraspReachProblem(scara, grasp_W, yaw, scene.gripper.pad_height);
  };
  rep.perception = pipeline.Run(rep.capture.frame, rep.capture.tray, *detector, reach);
  rep.detector = detector->name();
  rep.perception_wall = Since(t);
  const perception::ModelCloud cloud =
      geometry.mesh
          ? perception::SampleMesh(*geometry.mesh, 2000, 1)
          : perception::SampleCylinder(geometry.dims.radius, geometry.dims.length, 2000, 1);
  rep.evaluation = io::Evaluate(
      io::PosesOf(rep.perception, detector->name(), part_model.shape, geometry.mesh_path),
      rep.capture.truth, cloud);

  const int n = cell.num_parts();
  std::vector<int> part_at_hole(layout.holes.size(), -1);
  rep.parts.resize(n);
  for (int k = 0; k < n; ++k) {
    const PartPlacement& p = layout.parts[k];
    part_at_hole[p.hole_index] = k;
    PartRun& pr = rep.parts[k];
    pr.part = k;
    pr.hole = {p.row, p.col};
    pr.tilt = rep.settle.parts[k].tilt;
    TakePerception(rep.perception.parts[p.hole_index], rep.evaluation, &pr);
  }

  // looking again: a new frame of the cell as it is now, perceived around `next_hole` (every
  // hole when `next_hole` < 0) with the tray as the first frame found it; the holes not yet
  // picked take the new results
  const control::Reperceive policy = scene.pick.reperceive;
  rep.reperceive = policy;
  std::vector<char> picked(layout.holes.size(), 0);
  // the holes whose parts the search would look at for the next part: those within how far
  // it looked for obstacles (the first frame's; the pads' reach and 10 mm where none was
  // posed), the grasp axis and the neighbour each off their hole's centre by up to a hole
  // radius and leaning out by up to the length standing above the tray
  const double looked =
      std::max(rep.perception.obstacle_reach, perception::ObstacleReach(gripper, 0, 0));
  const double around =
      looked + 2 * layout.hole.radius + std::max(0.0, layout.part.length - layout.hole.depth);
  auto LookAgain = [&](int next_hole) {
    const auto t0 = std::chrono::steady_clock::now();
    const Capture cap = CaptureFrame(cell, renderer, nullptr, true);
    const auto again_detector =
        perception::MakeDetector(scene.perception.detector, part_model.shape, cap.tray, &cap.truth,
                                 seed + 1 + rep.reperceptions);
    perception::FrameScope scope;
    if (rep.perception.localised && rep.perception.tray_found.ok)
      scope.tray = rep.perception.tray_found;
    if (next_hole >= 0) {
      scope.holes.assign(layout.holes.size(), 0);
      const Eigen::Vector3d c = layout.holes[next_hole].X_WH.translation();
      for (size_t i = 0; i < layout.holes.size(); ++i) {
        scope.holes[i] = (layout.holes[i].X_WH.translation() - c).head<2>().norm() <= around;
      }
    }
    const perception::FrameResult again =
        pipeline.Run(cap.frame, cap.tray, *again_detector, reach, scope);
    const io::Evaluation scored = io::Evaluate(
        io::PosesOf(again, again_detector->name(), part_model.shape, geometry.mesh_path), cap.truth,
        cloud);
    for (size_t i = 0; i < layout.holes.size(); ++i) {
      if (picked[i] || (!scope.holes.empty() && !scope.holes[i])) continue;
      rep.perception.parts[i] = again.parts[i];
      if (part_at_hole[i] >= 0) TakePerception(again.parts[i], scored, &rep.parts[part_at_hole[i]]);
    }
    ++rep.reperceptions;
    rep.reperceive_wall += Since(t0);
  };

  // the picks
  t = std::chrono::steady_clock::now();
  PickSimulator picker(&cell);
  const control::PickCell pick_cell = PickCellOf(scene, layout);
  control::JointPosition q{scene.robot.park_j1, scene.robot.park_j2, 0, scene.robot.park_j4};
  int order = 0;
  bool look_again = false;
  // the next hole: the row-major program's, or of those left the one whose grasp has the most
  // slack from its neighbours (nothing near: the most; not graspable: the least), ties in the
  // program's order
  const std::vector<int> program = PickOrder(scene, layout);
  auto Slack = [&](int h) -> double {
    const perception::PartResult& r = rep.perception.parts[h];
    if (r.status != perception::PartStatus::kOk) return -INFINITY;
    return std::isfinite(r.neighbour_clearance)
               ? r.neighbour_clearance - r.neighbour_clearance_needed
               : INFINITY;
  };
  // with a frame before every pick, a part refused for want of room waits until a later pick
  // has taken a part out, and is looked at again then
  std::vector<int> deferred_at(layout.holes.size(), -1);
  auto Next = [&]() {
    int best = -1;
    for (const int h : program) {
      if (picked[h] || deferred_at[h] == rep.succeeded) continue;
      if (best < 0) best = h;
      if (scene.pick.order == control::PickOrderRule::kRowMajor) break;
      if (Slack(h) > Slack(best)) best = h;
    }
    return best;
  };
  rep.order = scene.pick.order;
  for (int h = Next(); h >= 0; h = Next()) {
    if (options.max_picks >= 0 && rep.attempted >= options.max_picks) break;
    if (look_again || deferred_at[h] >= 0) {
      LookAgain(policy == control::Reperceive::kEveryPick ? h : -1);
      look_again = false;
    }
    picked[h] = 1;
    const perception::PartResult& r = rep.perception.parts[h];
    const int k = part_at_hole[h];
    PartRun* pr = k >= 0 ? &rep.parts[k] : nullptr;
    if (r.status != perception::PartStatus::kOk) {
      if (pr) {
        pr->failure = r.status == perception::PartStatus::kOutOfReach ? PickFailure::kUnreachable
                                                                      : PickFailure::kNoGrasp;
        pr->detail =
            "perception: " + pr->perception_status + (r.reason.empty() ? "" : ": " + r.reason);
        if (r.status == perception::PartStatus::kNoClearGrasp &&
            policy == control::Reperceive::kEveryPick) {
          picked[h] = 0;
          deferred_at[h] = rep.succeeded;
        }
      }
      continue;
    }
    control::PickTarget target;
    target.grasp_W = r.grasp.p_W;
    target.yaw = r.grasp.yaw;
    target.part_below_grasp = r.grasp.p_W.z() - LowestPointZ(r.X_WP, geometry.dims);
    const control::PickPlan plan =
        control::PlanPick(scara, scene.robot.limits, scene.pick, pick_cell, target, q);
    if (!plan.ok) {
      if (pr) {
        pr->failure = PickFailure::kUnreachable;
        pr->detail = plan.reason;
      }
      continue;
    }
    rep.motion_time += plan.cycle_time;
    if (!pr) {
      rep.phantoms.push_back({{h / scene.tray.cols, h % scene.tray.cols}, plan.cycle_time});
      q = plan.End();
      continue;
    }
    pr->order = order++;
    pr->attempted = true;
    pr->cycle_time = plan.cycle_time;
    pr->grasp_raised = plan.raised_by;
    pr->tool_yaw = control::ForwardKinematics(scara, plan.grasp_q).yaw;
    if (options.scorer == Scorer::kPhysics) {
      PickRecording recording;
      try {
        pr->outcome = picker.Execute(k, plan, options.record_failures ? &recording : nullptr);
        if (!pr->outcome.success && options.record_failures) pr->recording = std::move(recording);
      } catch (const std::exception& e) {
        // one pick's model went wrong; the cell is untouched and the other picks go on
        pr->outcome = PickOutcome();
        pr->outcome.failure = PickFailure::kSimulationError;
        pr->outcome.detail = std::string("simulation error: ") + e.what();
      }
      rep.pick_sim_time += pr->outcome.simulated_time;
    } else {
      pr->outcome = ScoreGeometric(GeometricPickOf(cell, picker, k, plan));
      if (pr->outcome.success) picker.Remove(k);
    }
    pr->success = pr->outcome.success;
    pr->failure = pr->outcome.failure;
    pr->detail = pr->outcome.detail;
    if (pr->failure == PickFailure::kJawOnNeighbour) {
      pr->clear_yaw_existed = ClearYawExisted(cell, picker, k);
      rep.jaw_on_neighbour_with_a_clear_yaw += pr->clear_yaw_existed;
    }
    ++rep.attempted;
    rep.succeeded += pr->success ? 1 : 0;
    q = plan.End();
    if (options.after_pick) options.after_pick(cell, picker, k);
    // a pick that touched the cell may have moved what the frame showed
    look_again = policy == control::Reperceive::kEveryPick ||
                 (policy == control::Reperceive::kAfterFailure && !pr->success);
  }
  rep.picks_wall = Since(t);
  rep.total_wall = Since(start);
  return rep;
}

}  // namespace traytwin::sim

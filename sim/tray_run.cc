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

namespace {

// The part model perception fits: the part's dimensions, and its mesh for a mesh part.
perception::PartModel PartModelOf(const PartGeometry& geometry) {
  perception::PartModel part_model;
  part_model.shape = {geometry.dims.radius, geometry.dims.length};
  part_model.mesh = geometry.mesh;
  return part_model;
}

// One tray's run once it has settled and the first frame is taken, phase by phase (RunTray
// runs them in turn): the first frame perceived and scored against the truth, then the picks,
// each planned and executed, with a frame looked at again where the scene's policy says so.
class TrayRun {
 public:
  // The perception every frame of the run goes through, and the picker.
  TrayRun(Cell& cell, Renderer& renderer, const RunOptions& options, RunReport* rep);

  // Perceives the first frame, on the frame alone (the ground truth only feeds the oracle
  // detector, if chosen).
  void PerceiveFirstFrame();
  // How far perception was off on the first frame, and each part's run as perception left it.
  void ScoreFirstFrame();
  // Picks the holes in the scene's order until none is left (or options.max_picks).
  void PickAll();

 private:
  void LookAgain(int next_hole);
  double Slack(int h) const;
  int Next() const;
  void PickHole(int h);
  void Execute(int k, const control::PickPlan& plan, PartRun* pr);

  Cell& cell_;
  Renderer& renderer_;
  const RunOptions& options_;
  const Scene& scene_;
  const Layout& layout_;
  const PartGeometry& geometry_;
  RunReport& rep_;
  const perception::PartModel part_model_;
  const GripperShape gripper_;
  const uint64_t seed_;
  const perception::Pipeline pipeline_;
  const control::ScaraModel scara_;
  const perception::ReachCheck reach_;
  perception::ModelCloud cloud_;   // the model's points the poses are scored with
  std::vector<int> part_at_hole_;  // the part in each hole, or -1
  PickSimulator picker_;

  // the picks' state
  control::Reperceive policy_ = control::Reperceive::kOnce;
  std::vector<char> picked_;  // the holes picked, or being picked
  // with a frame before every pick, a part refused for want of room waits until a later pick
  // has taken a part out, and is looked at again then
  std::vector<int> deferred_at_;
  double around_ = 0;  // how far around the next hole a frame looked at again perceives
  control::PickCell pick_cell_;
  control::JointPosition q_;  // the arm where the last pick left it
  std::vector<int> program_;  // the row-major program's order
  int order_ = 0;
  bool look_again_ = false;
};

TrayRun::TrayRun(Cell& cell, Renderer& renderer, const RunOptions& options, RunReport* rep)
    : cell_(cell),
      renderer_(renderer),
      options_(options),
      scene_(cell.scene()),
      layout_(cell.layout()),
      geometry_(cell.part_geometry()),
      rep_(*rep),
      part_model_(PartModelOf(geometry_)),
      gripper_(GripperShapeOf(scene_)),
      seed_(static_cast<uint64_t>(scene_.seed)),
      pipeline_(PerceptionOptionsOf(scene_), part_model_, gripper_, seed_),
      scara_(ScaraModelOf(scene_)),
      reach_([this](const Eigen::Vector3d& grasp_W, double yaw) {
        return control::GraspReachProblem(scara_, grasp_W, yaw, scene_.gripper.pad_height);
      }),
      picker_(&cell) {}

void TrayRun::PerceiveFirstFrame() {
  const auto detector = perception::MakeDetector(scene_.perception.detector, part_model_.shape,
                                                 rep_.capture.tray, &rep_.capture.truth, seed_);
  rep_.perception = pipeline_.Run(rep_.capture.frame, rep_.capture.tray, *detector, reach_);
  rep_.detector = detector->name();
}

void TrayRun::ScoreFirstFrame() {
  cloud_ = geometry_.mesh
               ? perception::SampleMesh(*geometry_.mesh, 2000, 1)
               : perception::SampleCylinder(geometry_.dims.radius, geometry_.dims.length, 2000, 1);
  const perception::CameraInfo camera =
      io::ScoringCamera(rep_.capture.frame.camera, rep_.capture.truth);
  rep_.evaluation = io::Evaluate(
      io::PosesOf(rep_.perception, rep_.detector, part_model_.shape, geometry_.mesh_path),
      rep_.capture.truth, cloud_, &camera);

  const int n = cell_.num_parts();
  part_at_hole_.assign(layout_.holes.size(), -1);
  rep_.parts.resize(n);
  for (int k = 0; k < n; ++k) {
    const PartPlacement& p = layout_.parts[k];
    part_at_hole_[p.hole_index] = k;
    PartRun& pr = rep_.parts[k];
    pr.part = k;
    pr.hole = {p.row, p.col};
    pr.tilt = rep_.settle.parts[k].tilt;
    TakePerception(rep_.perception.parts[p.hole_index], rep_.evaluation, &pr);
  }
}

// Looking again: a new frame of the cell as it is now, perceived around `next_hole` (every
// hole when `next_hole` < 0) with the tray as the first frame found it; the holes not yet
// picked take the new results.
void TrayRun::LookAgain(int next_hole) {
  const auto t0 = std::chrono::steady_clock::now();
  const Capture cap = CaptureFrame(cell_, renderer_, nullptr, true);
  const auto again_detector =
      perception::MakeDetector(scene_.perception.detector, part_model_.shape, cap.tray, &cap.truth,
                               seed_ + 1 + rep_.reperceptions);
  perception::FrameScope scope;
  if (rep_.perception.localised && rep_.perception.tray_found.ok)
    scope.tray = rep_.perception.tray_found;
  if (next_hole >= 0) {
    scope.holes.assign(layout_.holes.size(), 0);
    const Eigen::Vector3d c = layout_.holes[next_hole].X_WH.translation();
    for (size_t i = 0; i < layout_.holes.size(); ++i) {
      scope.holes[i] = (layout_.holes[i].X_WH.translation() - c).head<2>().norm() <= around_;
    }
  }
  const perception::FrameResult again =
      pipeline_.Run(cap.frame, cap.tray, *again_detector, reach_, scope);
  const perception::CameraInfo camera = io::ScoringCamera(cap.frame.camera, cap.truth);
  const io::Evaluation scored = io::Evaluate(
      io::PosesOf(again, again_detector->name(), part_model_.shape, geometry_.mesh_path), cap.truth,
      cloud_, &camera);
  for (size_t i = 0; i < layout_.holes.size(); ++i) {
    if (picked_[i] || (!scope.holes.empty() && !scope.holes[i])) continue;
    rep_.perception.parts[i] = again.parts[i];
    if (part_at_hole_[i] >= 0)
      TakePerception(again.parts[i], scored, &rep_.parts[part_at_hole_[i]]);
  }
  ++rep_.reperceptions;
  rep_.reperceive_wall += Since(t0);
}

// How much room the grasp of hole h has from its neighbours (nothing near: the most; not
// graspable: the least).
double TrayRun::Slack(int h) const {
  const perception::PartResult& r = rep_.perception.parts[h];
  if (r.status != perception::PartStatus::kOk) return -INFINITY;
  return std::isfinite(r.neighbour_clearance) ? r.neighbour_clearance - r.neighbour_clearance_needed
                                              : INFINITY;
}

// The next hole: the row-major program's, or of those left the one whose grasp has the most
// slack, ties in the program's order; -1 when none is left.
int TrayRun::Next() const {
  int best = -1;
  for (const int h : program_) {
    if (picked_[h] || deferred_at_[h] == rep_.succeeded) continue;
    if (best < 0) best = h;
    if (scene_.pick.order == control::PickOrderRule::kRowMajor) break;
    if (Slack(h) > Slack(best)) best = h;
  }
  return best;
}

void TrayRun::PickAll() {
  policy_ = scene_.pick.reperceive;
  rep_.reperceive = policy_;
  picked_.assign(layout_.holes.size(), 0);
  // the holes whose parts the search would look at for the next part: those within how far
  // it looked for obstacles (the first frame's; the pads' reach and 10 mm where none was
  // posed), the grasp axis and the neighbour each off their hole's centre by up to a hole
  // radius and leaning out by up to the length standing above the tray
  const double looked =
      std::max(rep_.perception.obstacle_reach, perception::ObstacleReach(gripper_, 0, 0));
  around_ =
      looked + 2 * layout_.hole.radius + std::max(0.0, layout_.part.length - layout_.hole.depth);

  pick_cell_ = PickCellOf(scene_, layout_);
  q_ = {scene_.robot.park_j1, scene_.robot.park_j2, 0, scene_.robot.park_j4};
  program_ = PickOrder(scene_, layout_);
  deferred_at_.assign(layout_.holes.size(), -1);
  rep_.order = scene_.pick.order;
  for (int h = Next(); h >= 0; h = Next()) {
    if (options_.max_picks >= 0 && rep_.attempted >= options_.max_picks) break;
    if (look_again_ || deferred_at_[h] >= 0) {
      LookAgain(policy_ == control::Reperceive::kEveryPick ? h : -1);
      look_again_ = false;
    }
    PickHole(h);
  }
}

// The pick of hole h: refused by perception, unreachable, a phantom (no part there), or
// planned and executed.
void TrayRun::PickHole(int h) {
  picked_[h] = 1;
  const perception::PartResult& r = rep_.perception.parts[h];
  const int k = part_at_hole_[h];
  PartRun* pr = k >= 0 ? &rep_.parts[k] : nullptr;
  if (r.status != perception::PartStatus::kOk) {
    if (pr) {
      pr->failure = r.status == perception::PartStatus::kOutOfReach ? PickFailure::kUnreachable
                                                                    : PickFailure::kNoGrasp;
      pr->detail =
          "perception: " + pr->perception_status + (r.reason.empty() ? "" : ": " + r.reason);
      if (r.status == perception::PartStatus::kNoClearGrasp &&
          policy_ == control::Reperceive::kEveryPick) {
        picked_[h] = 0;
        deferred_at_[h] = rep_.succeeded;
      }
    }
    return;
  }
  control::PickTarget target;
  target.grasp_W = r.grasp.p_W;
  target.yaw = r.grasp.yaw;
  target.part_below_grasp = r.grasp.p_W.z() - LowestPointZ(r.X_WP, geometry_.dims);
  const control::PickPlan plan =
      control::PlanPick(scara_, scene_.robot.limits, scene_.pick, pick_cell_, target, q_);
  if (!plan.ok) {
    if (pr) {
      pr->failure = PickFailure::kUnreachable;
      pr->detail = plan.reason;
    }
    return;
  }
  rep_.motion_time += plan.cycle_time;
  if (!pr) {
    rep_.phantoms.push_back({{h / scene_.tray.cols, h % scene_.tray.cols}, plan.cycle_time});
    q_ = plan.End();
    return;
  }
  pr->order = order_++;
  pr->attempted = true;
  pr->cycle_time = plan.cycle_time;
  pr->grasp_raised = plan.raised_by;
  pr->tool_yaw = control::ForwardKinematics(scara_, plan.grasp_q).yaw;
  Execute(k, plan, pr);
  ++rep_.attempted;
  rep_.succeeded += pr->success ? 1 : 0;
  q_ = plan.End();
  if (options_.after_pick) options_.after_pick(cell_, picker_, k);
  // a pick that touched the cell may have moved what the frame showed
  look_again_ = policy_ == control::Reperceive::kEveryPick ||
                (policy_ == control::Reperceive::kAfterFailure && !pr->success);
}

// The pick of part k by `plan`, simulated or scored geometrically, as the options say.
void TrayRun::Execute(int k, const control::PickPlan& plan, PartRun* pr) {
  if (options_.scorer == Scorer::kPhysics) {
    PickRecording recording;
    try {
      pr->outcome = picker_.Execute(k, plan, options_.record_failures ? &recording : nullptr);
      if (!pr->outcome.success && options_.record_failures) pr->recording = std::move(recording);
    } catch (const std::exception& e) {
      // one pick's model went wrong; the cell is untouched and the other picks go on
      pr->outcome = PickOutcome();
      pr->outcome.failure = PickFailure::kSimulationError;
      pr->outcome.detail = std::string("simulation error: ") + e.what();
    }
    rep_.pick_sim_time += pr->outcome.simulated_time;
  } else {
    pr->outcome = ScoreGeometric(GeometricPickOf(cell_, picker_, k, plan));
    if (pr->outcome.success) picker_.Remove(k);
  }
  pr->success = pr->outcome.success;
  pr->failure = pr->outcome.failure;
  pr->detail = pr->outcome.detail;
  if (pr->failure == PickFailure::kJawOnNeighbour) {
    pr->clear_yaw_existed = ClearYawExisted(cell_, picker_, k);
    rep_.jaw_on_neighbour_with_a_clear_yaw += pr->clear_yaw_existed;
  }
}

}  // namespace

RunReport RunTray(Cell& cell, Renderer& renderer, const RunOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  RunReport rep;
  rep.scorer = options.scorer;

  auto t = std::chrono::steady_clock::now();
  rep.settle = cell.Settle();
  rep.settle_wall = Since(t);

  t = std::chrono::steady_clock::now();
  rep.capture = CaptureFrame(cell, renderer, &rep.settle, true);
  rep.capture_wall = Since(t);

  t = std::chrono::steady_clock::now();
  TrayRun run(cell, renderer, options, &rep);
  run.PerceiveFirstFrame();
  rep.perception_wall = Since(t);
  run.ScoreFirstFrame();

  t = std::chrono::steady_clock::now();
  run.PickAll();
  rep.picks_wall = Since(t);
  rep.total_wall = Since(start);
  return rep;
}

}  // namespace traytwin::sim

#pragma once
/// One tray end to end: settle the parts, capture the RGB-D frame, run perception on it, and
/// pick every part it gives a grasp for, each pick planned in joint space and scored by the
/// physics or by geometry. The picks run one after another in the same cell, so whatever a
/// pick does to its neighbours, the next picks find.

#include <array>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "io/evaluation.h"
#include "perception/pipeline.h"
#include "sim/capture.h"
#include "sim/cell.h"
#include "sim/pick.h"
#include "sim/renderer.h"

namespace traytwin::sim {

enum class Scorer { kPhysics, kGeometric };
const char* ScorerName(Scorer scorer);
/// The scorer `name` names ("physics", "geometric"); throws InputError naming `file`, `line`
/// and `key` (the --scorer flag where there is no file) for any other text.
Scorer ParseScorer(const std::string& name, const std::string& file = "", int line = 0,
                   const std::string& key = "--scorer");

struct RunOptions {
  Scorer scorer = Scorer::kPhysics;
  /// Keep the recording of every failed physics pick (for its video).
  bool record_failures = true;
  /// Pick at most this many parts, the first in the pick order (-1: every part perception gives
  /// a grasp for); the parts left are not attempted. For a look at a large tray's physics
  /// without simulating every pick.
  int max_picks = -1;
  /// Called after each pick of part k has been executed: a scripted disturbance of the cell
  /// (a neighbour nudged), for tests and what-if runs. Empty: none.
  std::function<void(Cell& cell, PickSimulator& picker, int k)> after_pick;
};

struct PartRun {
  int part = -1;  ///< cell part index
  std::array<int, 2> hole{};
  double tilt = 0;  ///< true tilt once settled, radians
  int order = -1;   ///< place in the pick order (-1: not attempted)
  // perception
  std::string perception_status;
  std::string perception_reason;
  int points = 0;  ///< depth points perception segmented for the part
  bool posed = false;
  double grasp_error = 0;  ///< grasp point to the true axis, metres (posed only)
  double axis_error = 0;   ///< radians (posed only)
  // the pick
  bool attempted = false;  ///< a pick was planned and executed
  bool success = false;
  PickFailure failure = PickFailure::kNone;
  /// For jaw_on_neighbour: with the true poses, a closing direction of the grasp search would
  /// have kept the pads clear (perception's error) rather than none (the layout's).
  bool clear_yaw_existed = false;
  std::string detail;
  double cycle_time = 0;    ///< of the planned motion, seconds
  double grasp_raised = 0;  ///< how far the plan raised the grasp to keep the pads above the tray
  /// The grasp point's depth below the part's top that perception chose (of its heights).
  double grasp_depth_below_top = 0;
  PickOutcome outcome;
  std::optional<PickRecording> recording;
  double tool_yaw = 0;  ///< closing direction at the grasp (for the video's view)
};

/// A grasp perception gave for a hole that holds no part.
struct PhantomPick {
  std::array<int, 2> hole{};
  double cycle_time = 0;
};

struct RunReport {
  Scorer scorer = Scorer::kPhysics;
  SettleReport settle;
  Capture capture;
  perception::FrameResult perception;
  std::string detector;  ///< the detector's name
  io::Evaluation evaluation;
  std::vector<PartRun> parts;  ///< one per part in the cell, in cell order
  std::vector<PhantomPick> phantoms;
  // wall-clock seconds
  double settle_wall = 0, capture_wall = 0, perception_wall = 0, picks_wall = 0, total_wall = 0;
  /// Simulated seconds the picks' physics ran.
  double pick_sim_time = 0;
  /// Planned motion time of all picks, phantoms included.
  double motion_time = 0;
  int attempted = 0, succeeded = 0;
  /// The scene's pick.reperceive, the frames taken after the first and their wall time
  /// (render and perception).
  control::Reperceive reperceive = control::Reperceive::kOnce;
  control::PickOrderRule order = control::PickOrderRule::kRowMajor;
  int reperceptions = 0;
  /// Pads on a neighbour where, with the true poses, a clear closing direction existed.
  int jaw_on_neighbour_with_a_clear_yaw = 0;
  double reperceive_wall = 0;
};

/// Runs the whole job on a freshly built cell (Cell::Reset state). `renderer` must belong to
/// the cell's model, with its GL context current.
RunReport RunTray(Cell& cell, Renderer& renderer, const RunOptions& options = {});

/// The pick order of the holes (row-major indices): row by row from the row nearest the
/// drop-off, alternating direction, the order a teach pendant program would use.
std::vector<int> PickOrder(const Scene& scene, const Layout& layout);

/// The planner's view of the cell: the tray's top and the highest a standing part can reach.
control::PickCell PickCellOf(const Scene& scene, const Layout& layout);

}  // namespace traytwin::sim

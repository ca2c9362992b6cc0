// Every numeric key of the scene schema at the lowest and at the highest value its range
// allows, the others at their defaults: the scene must build, render, settle and have every
// part picked by the physics, or be refused at load, or have its parts refused by perception,
// for a reason this file names (the cell's, said as such in the message). The keys are taken
// from the schema itself, so a key added later is covered, and is expected to work at both
// ends until its exception is written here.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "common/errors.h"
#include "common/yaml_fields.h"
#include "sim/cell.h"
#include "sim/cell_limits.h"
#include "sim/renderer.h"
#include "sim/tray_run.h"
#include "tests/sim/test_gl.h"

namespace traytwin::sim {
namespace {

using yaml::FieldVisitor;
using yaml::Range;
using yaml::Unit;

// One end of a key's range, as YAML text in the file's unit.
struct Corner {
  std::string key;
  std::string value;
  std::string Name() const { return key + "=" + value; }
};

// The ends of every numeric key's range (numbers, whole numbers, the numbers of `auto` keys,
// 3-vectors with all three at the end).
class CornerCollector : public FieldVisitor {
 public:
  CornerCollector(std::string prefix, std::vector<Corner>* out)
      : prefix_(std::move(prefix)), out_(out) {}
  void Number(const char* key, double*, Unit, Range r, const char*) override { Add(key, r, false); }
  void Integer(const char* key, int*, Range r, const char*) override { Add(key, r, false); }
  void AutoNumber(const char* key, std::optional<double>*, Unit, Range r, const char*) override {
    Add(key, r, false);
  }
  void AutoInteger(const char* key, std::optional<int>*, Range r, const char*) override {
    Add(key, r, false);
  }
  void Vector3(const char* key, Eigen::Vector3d*, Unit, Range r, const char*) override {
    Add(key, r, true);
  }
  void Flag(const char*, bool*, const char*) override {}
  void Text(const char*, std::string*, const char*) override {}
  void Choice(const char*, int*, const std::vector<const char*>&, const char*) override {}
  void CellList(const char*, std::vector<yaml::Cell>*, const char*) override {}
  void Section(const char* key, const std::function<void(FieldVisitor&)>& fields,
               const char*) override {
    CornerCollector inner(prefix_ + key + ".", out_);
    fields(inner);
  }

 private:
  void Add(const char* key, Range r, bool vector) {
    for (double v : {r.lo, r.hi}) {
      if (!std::isfinite(v)) continue;
      const std::string x = yaml::FormatNumber(v);
      out_->push_back({prefix_ + key, vector ? "[" + x + ", " + x + ", " + x + "]" : x});
    }
  }
  std::string prefix_;
  std::vector<Corner>* out_;
};

std::vector<Corner> AllCorners() {
  Scene defaults;
  std::vector<Corner> corners;
  CornerCollector collector("", &corners);
  defaults.Fields(collector);
  return corners;
}

// What a corner is allowed to do instead of working: be refused at load with a message that
// holds `why`, or run and settle, and have parts not picked, each for a reason that holds it
// (every other part picked).
enum class Instead { kRefusedAtLoad, kNotPicked };
struct Exception {
  Instead instead;
  std::string why;
};

// The corners that do not work, and why. Refusals at load name the relation that a value at
// the end of its own range breaks with the defaults of the others (the cell's geometry, reach,
// view, physics); perception refusals are options set past what any frame of the cell gives.
const std::map<std::string, Exception>& Exceptions() {
  static const std::map<std::string, Exception> table = {
      // the tray: too big for the camera's view and the arm's reach, walls, floor, clearance
      {"tray.rows=32", {Instead::kRefusedAtLoad, "the tray is not wholly in view"}},
      {"tray.cols=32", {Instead::kRefusedAtLoad, "is out of the arm's reach"}},
      {"tray.pitch_mm=5", {Instead::kRefusedAtLoad, "leaves walls under 2 mm between 14 mm holes"}},
      {"tray.pitch_mm=200", {Instead::kRefusedAtLoad, "the tray is not wholly in view"}},
      {"tray.hole_diameter_mm=2",
       {Instead::kRefusedAtLoad, "leaves no clearance for a 10 mm part"}},
      {"tray.hole_diameter_mm=150",
       {Instead::kRefusedAtLoad, "leaves walls under 2 mm between 150 mm holes"}},
      {"tray.hole_depth_mm=1", {Instead::kRefusedAtLoad, "is shallower than the part's radius"}},
      {"tray.hole_depth_mm=200",
       {Instead::kRefusedAtLoad, "leaves a floor under 2 mm in a 22 mm tray"}},
      {"tray.thickness_mm=2",
       {Instead::kRefusedAtLoad, "leaves a floor under 2 mm in a 2 mm tray"}},
      {"tray.position_mm=[-5000, -5000, -5000]",
       {Instead::kRefusedAtLoad, "the finger tips travel from"}},
      {"tray.position_mm=[5000, 5000, 5000]",
       {Instead::kRefusedAtLoad, "the finger tips travel from"}},
      // the part: too small to see, too big for the hole, too long for the stroke, too light
      // for the squeeze; too heavy for the pads' friction, which the failed picks say
      {"part.diameter_mm=1", {Instead::kRefusedAtLoad, "makes the pads sink"}},
      {"part.diameter_mm=100", {Instead::kRefusedAtLoad, "leaves no clearance for a 100 mm part"}},
      {"part.length_mm=2", {Instead::kRefusedAtLoad, "too little to grip"}},
      {"part.length_mm=300", {Instead::kRefusedAtLoad, "the finger tips travel from"}},
      {"part.mass_g=0.01",
       {Instead::kRefusedAtLoad, "makes the pads sink 125 mm into each side of the part"}},
      {"part.mass_g=10000",
       {Instead::kNotPicked, "is more than the pads' friction holds, 2 mu F = 30.00 N"}},
      {"occupancy.position_jitter_mm=50",
       {Instead::kRefusedAtLoad, "would push parts into the hole wall"}},
      {"tilt.min_deg=60", {Instead::kRefusedAtLoad, "is above max_deg 12"}},
      {"tilt.max_deg=0", {Instead::kRefusedAtLoad, "tilt.min_deg: 1 is above max_deg 0"}},
      {"tilt.max_deg=60", {Instead::kRefusedAtLoad, "leans at most 15.1 deg"}},
      // the camera: the tray out of view, or parts it cannot resolve above the tray's noise
      {"camera.width=16", {Instead::kRefusedAtLoad, "the tray is not wholly in view"}},
      {"camera.height=16", {Instead::kRefusedAtLoad, "no part could be told from the tray"}},
      {"camera.fovy_deg=5", {Instead::kRefusedAtLoad, "the tray is not wholly in view"}},
      {"camera.fovy_deg=150", {Instead::kRefusedAtLoad, "no part could be told from the tray"}},
      {"camera.distance_mm=50", {Instead::kRefusedAtLoad, "the tray is not wholly in view"}},
      {"camera.distance_mm=5000", {Instead::kRefusedAtLoad, "the tray is not wholly in view"}},
      {"camera.target_mm=[-5000, -5000, -5000]",
       {Instead::kRefusedAtLoad, "the tray is not wholly in view"}},
      {"camera.target_mm=[5000, 5000, 5000]",
       {Instead::kRefusedAtLoad, "the tray is not wholly in view"}},
      {"camera.znear_mm=10000", {Instead::kRefusedAtLoad, "must be beyond znear_mm"}},
      {"camera.zfar_mm=20", {Instead::kRefusedAtLoad, "must be beyond znear_mm"}},
      {"camera.zfar_mm=20000", {Instead::kRefusedAtLoad, "a 16-bit depth.png cannot hold zfar"}},
      {"camera.depth_unit_mm=0.01",
       {Instead::kRefusedAtLoad, "a 16-bit depth.png cannot hold zfar"}},
      {"camera.depth_unit_mm=10", {Instead::kRefusedAtLoad, "no part could be told from the tray"}},
      {"camera.noise.baseline_mm=1",
       {Instead::kRefusedAtLoad, "no part could be told from the tray"}},
      {"camera.noise.subpixel_px=2",
       {Instead::kRefusedAtLoad, "no part could be told from the tray"}},
      // a camera that drops every match gives no depth to find the tray in
      {"camera.noise.dropout=1", {Instead::kNotPicked, "the tray was not found in the frame"}},
      // the robot: reach, stroke, parked pose within the limits
      {"robot.base_position_mm=[-5000, -5000, -5000]",
       {Instead::kRefusedAtLoad, "the finger tips travel from"}},
      {"robot.base_position_mm=[5000, 5000, 5000]",
       {Instead::kRefusedAtLoad, "the finger tips travel from"}},
      {"robot.base_yaw_deg=-180", {Instead::kRefusedAtLoad, "is out of the arm's reach"}},
      {"robot.base_yaw_deg=180", {Instead::kRefusedAtLoad, "is out of the arm's reach"}},
      {"robot.link1_mm=50", {Instead::kRefusedAtLoad, "is out of the arm's reach"}},
      {"robot.link1_mm=2000", {Instead::kRefusedAtLoad, "is out of the arm's reach"}},
      {"robot.link2_mm=50", {Instead::kRefusedAtLoad, "is out of the arm's reach"}},
      {"robot.link2_mm=2000", {Instead::kRefusedAtLoad, "is out of the arm's reach"}},
      {"robot.column_height_mm=50", {Instead::kRefusedAtLoad, "the finger tips travel from"}},
      {"robot.column_height_mm=3000", {Instead::kRefusedAtLoad, "the finger tips travel from"}},
      {"robot.tool_length_mm=10",
       {Instead::kRefusedAtLoad, "leaves under 10 mm of quill above the gripper"}},
      {"robot.tool_length_mm=1000", {Instead::kRefusedAtLoad, "the finger tips travel from"}},
      {"robot.z_stroke_mm=10", {Instead::kRefusedAtLoad, "the finger tips travel from"}},
      {"robot.j1_limit_deg=10",
       {Instead::kRefusedAtLoad, "the parked pose lies outside the joint limits"}},
      {"robot.j2_limit_deg=10",
       {Instead::kRefusedAtLoad, "the parked pose lies outside the joint limits"}},
      {"robot.park_j1_deg=-180",
       {Instead::kRefusedAtLoad, "the parked pose lies outside the joint limits"}},
      {"robot.park_j1_deg=180",
       {Instead::kRefusedAtLoad, "the parked pose lies outside the joint limits"}},
      {"robot.park_j2_deg=-170",
       {Instead::kRefusedAtLoad, "the parked pose lies outside the joint limits"}},
      {"robot.park_j2_deg=170",
       {Instead::kRefusedAtLoad, "the parked pose lies outside the joint limits"}},
      {"robot.park_j4_deg=-720",
       {Instead::kRefusedAtLoad, "the parked pose lies outside the joint limits"}},
      {"robot.park_j4_deg=720",
       {Instead::kRefusedAtLoad, "the parked pose lies outside the joint limits"}},
      // the gripper: an opening narrower than the part, pads taller than the tool, a squeeze so
      // hard that the soft contacts give way; too weak to hold the part, which the picks say
      {"gripper.opening_mm=2", {Instead::kRefusedAtLoad, "does not open over a 10 mm part"}},
      {"gripper.pad_height_mm=100",
       {Instead::kRefusedAtLoad, "leaves under 10 mm of quill above the gripper"}},
      {"gripper.force_n=0.1",
       {Instead::kNotPicked, "is more than the pads' friction holds, 2 mu F = 0.20 N"}},
      {"gripper.force_n=1000",
       {Instead::kRefusedAtLoad, "makes the pads sink 4.5 mm into each side of the part"}},
      // the physics: a step above the contacts' time constant, contacts stiffer than the step
      // resolves, softer than the parts' weight allows, a settling shorter than its window
      {"physics.timestep_ms=10", {Instead::kRefusedAtLoad, "4 is below twice the timestep"}},
      {"physics.contact_timeconst_ms=0.2",
       {Instead::kRefusedAtLoad, "0.2 is below twice the timestep"}},
      {"physics.contact_timeconst_ms=20", {Instead::kRefusedAtLoad, "makes the pads sink"}},
      {"physics.settle_hold_s=10",
       {Instead::kRefusedAtLoad, "10 s is longer than settle_max_s 3 s"}},
      {"physics.settle_max_s=0.01", {Instead::kRefusedAtLoad, "settling ends before one window"}},
      // perception: a sensor believed so noisy that the parts vanish in it, a band around the
      // top face deeper than the parts stand, clearances and point counts no part could meet,
      // a grasp off the part or wider than the jaws
      {"perception.sensor.baseline_mm=1",
       {Instead::kRefusedAtLoad, "no part could be told from the tray"}},
      {"perception.sensor.subpixel_px=2",
       {Instead::kRefusedAtLoad, "no part could be told from the tray"}},
      {"perception.tray.localisation.inlier_sigmas=20",
       {Instead::kRefusedAtLoad, "the top face's band would take in the parts"}},
      {"perception.segmentation.surface_clearance_mm=0",
       {Instead::kRefusedAtLoad, "is below one sigma of the tray's height noise"}},
      {"perception.segmentation.surface_clearance_mm=100",
       {Instead::kRefusedAtLoad, "no part could be told from the tray"}},
      {"perception.segmentation.min_found_points=100000",
       {Instead::kRefusedAtLoad, "perception needs 100000"}},
      {"perception.segmentation.min_points=100000",
       {Instead::kRefusedAtLoad, "perception needs 100000"}},
      {"perception.grasp.depth_below_top_mm=1000",
       {Instead::kRefusedAtLoad, "puts the grasp below the tray's top"}},
      {"perception.grasp.min_depth_below_top_mm=1000",
       {Instead::kRefusedAtLoad, "is deeper than the deepest grasp tried"}},
      {"perception.grasp.clearance_mm=100",
       {Instead::kRefusedAtLoad, "of room for each jaw does not fit"}},
      // the pick: a drop-off out of reach, a carrying height above the quill's, pads kept above
      // the parts, a success margin above the lift
      {"pick.dropoff_mm=[-5000, -5000, -5000]",
       {Instead::kRefusedAtLoad, "is out of the arm's reach"}},
      {"pick.dropoff_mm=[5000, 5000, 5000]",
       {Instead::kRefusedAtLoad, "is out of the arm's reach"}},
      {"pick.travel_clearance_mm=200",
       {Instead::kRefusedAtLoad, "would carry the part higher than the quill lifts"}},
      {"pick.floor_clearance_mm=50", {Instead::kRefusedAtLoad, "keeps the pads' bottom too high"}},
      {"pick.success_margin_mm=500",
       {Instead::kRefusedAtLoad, "is more than the lift raises the part"}},
      // calibration errors beyond the tray localisation's search
      {"calibration.camera_position_error_mm=100",
       {Instead::kRefusedAtLoad, "is beyond the 5 mm the tray localisation searches"}},
      {"calibration.camera_rotation_error_deg=10",
       {Instead::kRefusedAtLoad, "is beyond the 1 deg the tray localisation searches"}},
      {"calibration.tray_position_error_mm=100",
       {Instead::kRefusedAtLoad, "is beyond the 5 mm the tray localisation searches"}},
      {"calibration.tray_rotation_error_deg=10",
       {Instead::kRefusedAtLoad, "is beyond the 1 deg the tray localisation searches"}},
      // perception told to expect a sensor other than the camera, so that the top face's band
      // (the believed depth noise) or what lies clear of the rims (the believed lateral noise)
      // cannot hold the share of the face's points the localisation requires, or told to require
      // more than the band holds under Gaussian noise; a camera whose lateral noise leaves no
      // face clear of the rims
      {"camera.noise.lateral_px=5",
       {Instead::kRefusedAtLoad, "lies that far clear of the holes and the outline"}},
      {"perception.sensor.subpixel_px=0",
       {Instead::kRefusedAtLoad, "the top face's band of 3 sigma holds 4.5 %"}},
      {"perception.sensor.lateral_px=5",
       {Instead::kRefusedAtLoad, "lies that far clear of the holes and the outline"}},
      {"perception.tray.localisation.min_plane_fraction=1",
       {Instead::kRefusedAtLoad, "must be below erf(inlier_sigmas / sqrt 2)"}},
      // the same short of the load's necessary bounds, or a search with fewer points than the
      // frame needs: the tray's localisation says what it found short of what it requires
      {"perception.sensor.baseline_mm=500", {Instead::kNotPicked, "tray not found"}},
      {"perception.tray.localisation.max_points=100", {Instead::kNotPicked, "tray not found"}},
      {"perception.tray.localisation.min_edge_fraction=1",
       {Instead::kNotPicked, "of the predicted rim and outline samples"}},
      // fit tolerances set below the sensor's noise: even a perfect fit leaves an RMS of the
      // smaller of its sigmas, and has too few samples that close
      {"perception.icp.max_correspondence_mm=0.01",
       {Instead::kRefusedAtLoad, "of a perfect fit's samples"}},
      {"perception.acceptance.max_rmse_mm=0.01",
       {Instead::kRefusedAtLoad, "RMS the sensor's noise leaves on a perfect fit"}},
      // the bottom's tolerance below what the fit can tell
      {"perception.acceptance.max_bottom_offset_mm=0.01",
       {Instead::kNotPicked, "(at most 0.0 mm allowed)"}},
  };
  return table;
}

// What a corner did.
struct Outcome {
  bool refused = false;
  std::string message;  // the refusal, or the first failed part's reason
  int parts = 0, picked = 0, phantoms = 0;
  bool settled = false;
  std::vector<std::string> failures;  // every part not picked: its reason
};

// The scene text of a corner: the default cell with `corner` set and, where the key does not
// concern how many parts there are, three of them (the far corners of the tray and its middle).
std::string SceneText(const Corner& corner) {
  static const std::set<std::string> count_keys = {"tray.rows", "tray.cols",
                                                   "occupancy.fill_fraction"};
  std::string text = "seed: 1\n";
  text = yaml::Override(text, corner.Name(), corner.key, corner.value);
  if (!count_keys.count(corner.key)) {
    text = yaml::Override(text, corner.Name(), "occupancy.filled", "[[0, 0], [7, 7], [4, 4]]");
  }
  return text;
}

// The whole tray run of `scene`, picks scored by the physics.
RunReport RunScene(const Scene& scene, int max_picks = -1) {
  test_gl::Shared();
  Cell cell(scene);
  Renderer renderer(cell.model());
  RunOptions options;
  options.scorer = Scorer::kPhysics;
  options.record_failures = false;
  options.max_picks = max_picks;
  return RunTray(cell, renderer, options);
}

Outcome RunCorner(const std::string& text, const std::string& name, int max_picks = -1) {
  Outcome out;
  Scene scene;
  try {
    scene = LoadSceneText(text, name);
  } catch (const InputError& e) {
    out.refused = true;
    out.message = e.what();
    return out;
  }
  const RunReport rep = RunScene(scene, max_picks);
  out.parts = static_cast<int>(rep.parts.size());
  out.picked = rep.succeeded;
  out.phantoms = static_cast<int>(rep.phantoms.size());
  out.settled = rep.settle.all_at_rest && rep.settle.all_in_hole;
  for (const PartRun& p : rep.parts) {
    if (p.success || (max_picks >= 0 && !p.attempted && p.failure == PickFailure::kNone)) continue;
    out.failures.push_back(std::string(FailureName(p.failure)) + ": " + p.detail);
  }
  if (!out.failures.empty()) out.message = out.failures.front();
  return out;
}

// The corners in the schema's sections, one test each (so that two run at once under ctest -j).
std::vector<std::string> Sections() {
  std::vector<std::string> sections;
  for (const Corner& c : AllCorners()) {
    const std::string s = c.key.substr(0, c.key.find('.'));
    if (sections.empty() || sections.back() != s) sections.push_back(s);
  }
  return sections;
}

class RangeCorners : public ::testing::TestWithParam<std::string> {};

TEST_P(RangeCorners, EachEndOfEachRangeWorksOrFailsForTheCellsReason) {
  int ran = 0;
  for (const Corner& corner : AllCorners()) {
    if (corner.key.substr(0, corner.key.find('.')) != GetParam()) continue;
    ++ran;
    const std::string name = corner.Name();
    const Outcome out = RunCorner(SceneText(corner), name);
    const auto ex = Exceptions().find(name);
    std::string verdict;
    if (out.refused) {
      verdict = "refused at load: " + out.message;
    } else {
      verdict = std::to_string(out.picked) + " of " + std::to_string(out.parts) + " picked" +
                (out.settled ? "" : ", NOT SETTLED") +
                (out.message.empty() ? "" : "; " + out.message);
    }
    std::printf("corner %-55s %s\n", name.c_str(), verdict.substr(0, 200).c_str());
    SCOPED_TRACE(name + ": " + verdict);
    EXPECT_EQ(out.phantoms, 0) << "perception gave grasps for empty holes";
    if (ex == Exceptions().end()) {
      EXPECT_FALSE(out.refused);
      EXPECT_TRUE(out.settled);
      EXPECT_EQ(out.picked, out.parts);
      continue;
    }
    if (ex->second.instead == Instead::kRefusedAtLoad) {
      ASSERT_TRUE(out.refused);
      EXPECT_NE(out.message.find(ex->second.why), std::string::npos)
          << "expected: " << ex->second.why;
    } else {
      ASSERT_FALSE(out.refused);
      EXPECT_TRUE(out.settled);
      EXPECT_FALSE(out.failures.empty());
      for (const std::string& f : out.failures) {
        EXPECT_NE(f.find(ex->second.why), std::string::npos)
            << f << "; expected: " << ex->second.why;
      }
    }
  }
  EXPECT_GT(ran, 0);
}

INSTANTIATE_TEST_SUITE_P(Schema, RangeCorners, ::testing::ValuesIn(Sections()),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                           return info.param;
                         });

// The most holes the physics is sized for (kMaxHoles), every one filled, in a cell whose arm
// reaches and camera sees them all: it builds (a keyframe of its 1792 start numbers did not
// load, a stack linear in the parts overflowed), every part settles in its hole, perception
// poses every part, and the first picks in the pick order succeed (simulating all 256 would
// take a minute).
TEST(RangeCornersLimits, TheLargestTrayBuildsRendersSettlesAndPicks) {
  const int side = static_cast<int>(std::lround(std::sqrt(kMaxHoles)));
  ASSERT_EQ(side * side, kMaxHoles);
  const std::string text = "tray: {rows: " + std::to_string(side) +
                           ", cols: " + std::to_string(side) +
                           ", pitch_mm: 14, hole_diameter_mm: 12}\n"
                           "occupancy: {position_jitter_mm: 0.5}\ntilt: {fraction: 0}\n"
                           "gripper: {opening_mm: 12, pad_thickness_mm: 1.5}\n";
  const Outcome out = RunCorner(text, "largest tray", 5);
  ASSERT_FALSE(out.refused) << out.message;
  EXPECT_EQ(out.parts, kMaxHoles);
  EXPECT_TRUE(out.settled);
  EXPECT_EQ(out.picked, 5) << out.message;
  EXPECT_EQ(out.phantoms, 0);
  std::printf("largest tray: %d parts, settled %d, %d of 5 picked\n", out.parts, out.settled,
              out.picked);
}

// The lightest part the squeeze allows (the pads sinking a tenth of its radius) and one of 90 %
// of the heaviest the pads' friction holds are picked; the pads sink as PadSink says.
TEST(RangeCornersLimits, TheLightestAndHeaviestPartsTheGripperAllowsArePicked) {
  const Scene defaults;
  const double radius = 0.5 * defaults.part.diameter;
  const double lightest = PadSink(defaults.gripper.force, defaults.physics.contact_timeconst, 1.0) /
                          (kMaxSinkOfRadius * radius);
  const double heaviest = HeaviestHeldMass(defaults.gripper.force, GripFriction(defaults),
                                           defaults.robot.limits.accel[2]);
  for (const double mass : {1.001 * lightest, 0.9 * heaviest}) {
    const std::string text = "part: {mass_g: " + yaml::FormatNumber(std::round(mass * 1e6) / 1e3) +
                             "}\noccupancy: {filled: [[0, 0], [7, 7], [4, 4]]}\n";
    SCOPED_TRACE(text);
    const Scene scene = LoadSceneText(text, "mass");
    const RunReport rep = RunScene(scene);
    EXPECT_EQ(rep.succeeded, 3);
    for (const PartRun& p : rep.parts) {
      EXPECT_TRUE(p.success) << FailureName(p.failure) << ": " << p.detail;
      const double sink = 0.5 * (2 * radius - p.outcome.grip_width);
      const double predicted =
          PadSink(defaults.gripper.force, defaults.physics.contact_timeconst, scene.part.mass);
      std::printf("mass %.4g g: the pads sink %.3f mm a side, PadSink %.3f mm\n",
                  scene.part.mass * 1e3, sink * 1e3, predicted * 1e3);
      // within a fifth of the prediction, and the 0.05 mm the jaws' closing leaves either way
      EXPECT_NEAR(sink, predicted, 0.2 * predicted + 0.05e-3);
    }
  }
}

TEST(RangeCornersTable, NamesOnlyCornersOfTheSchema) {
  std::set<std::string> names;
  for (const Corner& c : AllCorners()) names.insert(c.Name());
  for (const auto& [name, ex] : Exceptions())
    EXPECT_TRUE(names.count(name)) << name << " is no corner of the schema";
  EXPECT_GT(names.size(), 200u);
}

}  // namespace
}  // namespace traytwin::sim

// Every numeric key of the scene schema at the lowest and at the highest value its range
// allows, the others at their defaults: the scene must build, render, settle and have every
// part picked by the physics, or be refused at load, or have its parts refused by perception,
// for a reason range_corners_exceptions.cc names (the cell's, said as such in the message). The
// keys are taken from the schema itself, so a key added later is covered, and is expected to
// work at both ends until its exception is written there.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <set>
#include <string>
#include <vector>

#include "common/errors.h"
#include "common/yaml_fields.h"
#include "sim/cell.h"
#include "sim/cell_limits.h"
#include "sim/renderer.h"
#include "sim/tray_run.h"
#include "tests/sim/range_corners_exceptions.h"
#include "tests/sim/test_gl.h"

namespace traytwin::sim {
namespace {

using range_corners::Exceptions;
using range_corners::Instead;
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
                             "}\noccupancy: {filled: [[0, 0], [7, 7], [4, 4]]}\n"
                             // upright: across a part leant by t the pads close on a chord of
                             // up to d / cos t (10.19 mm for 10 mm at 11 deg), not on d
                             "tilt: {fraction: 0}\n";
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

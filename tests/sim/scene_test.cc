#include "sim/scene.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "common/errors.h"
#include "sim/cell.h"
#include "tests/common/input_errors.h"
#include "tests/sim/test_scenes.h"

namespace traytwin::sim {
namespace {

using test_scenes::AllSceneFiles;
using test_scenes::SceneFile;

// The message LoadSceneText throws for `text`.
std::string ErrorOf(const std::string& text) {
  try {
    LoadSceneText(text, "bad.yaml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

#define EXPECT_ERROR(text, pattern) \
  EXPECT_TRUE(std::regex_search(ErrorOf(text), std::regex(pattern))) << ErrorOf(text)

TEST(Scene, DefaultsAreValid) {
  EXPECT_NO_THROW(ValidateScene(Scene{}, yaml::SourceMap("defaults")));
}

TEST(Scene, DefaultSceneFileStatesTheDefaults) {
  const Scene file = LoadScene(SceneFile("default.yaml"));
  EXPECT_EQ(SaveScene(file), SaveScene(Scene{}));
}

TEST(Scene, EverySceneFileLoadsAndRoundTrips) {
  const auto files = AllSceneFiles();
  ASSERT_GE(files.size(), 3u);
  for (const std::string& f : files) {
    SCOPED_TRACE(f);
    const Scene a = LoadScene(f);
    const std::string saved = SaveScene(a);
    const Scene b = LoadSceneText(saved, f + " (saved)", a.base_dir);
    EXPECT_EQ(SaveScene(b), saved);
    EXPECT_NEAR(b.camera.tilt, a.camera.tilt, 1e-15);
    EXPECT_EQ(b.tray.pitch, a.tray.pitch);
    EXPECT_EQ(b.occupancy.empty, a.occupancy.empty);
  }
}

TEST(Scene, SchemaTableInTheDocsIsCurrent) {
  std::ifstream in(std::string(TRAYTWIN_SOURCE_DIR) + "/scenes/README.md");
  std::stringstream docs;
  docs << in.rdbuf();
  std::istringstream table(DescribeSceneSchema());
  std::string row;
  int rows = 0;
  while (std::getline(table, row)) {
    EXPECT_NE(docs.str().find(row), std::string::npos)
        << "scenes/README.md lacks this row of `traytwin scene --schema` "
           "(scripts/update_schema_docs.sh rewrites the table):\n"
        << row;
    ++rows;
  }
  EXPECT_GT(rows, 60);
}

TEST(Scene, UnknownKeyNamesFileLineAndKey) {
  EXPECT_ERROR(
      "seed: 1\ntray:\n  pich_mm: 20\n",
      R"(^bad\.yaml:3: tray\.pich_mm: unknown key \(known keys here: rows, cols, pitch_mm)");
}

TEST(Scene, WrongTypeNamesTheKey) {
  EXPECT_ERROR("tray:\n  rows: eight\n",
               R"(^bad\.yaml:2: tray\.rows: expected a whole number, got 'eight')");
  EXPECT_ERROR("camera:\n  depth_model: kinect\n",
               R"(camera\.depth_model: 'kinect' is not one of: ideal, d415)");
}

TEST(Scene, OutOfRangeGivesTheAllowedRange) {
  EXPECT_ERROR("camera:\n  width: 5\n",
               R"(^bad\.yaml:2: camera\.width: 5 is out of range; allowed \[16, 4096\]$)");
  EXPECT_ERROR("gripper:\n  opening_mm: -3\n",
               R"(gripper\.opening_mm: -3 is out of range; allowed \[2, 200\] mm)");
}

// A scene changed in code is refused as the same values in a file would be: a value out of its
// range, and values wrong together.
TEST(Scene, ASceneChangedInCodeIsCheckedAsAFileWouldBe) {
  const Scene base = LoadScene(test_scenes::SceneFile("default.yaml"));
  EXPECT_EQ(test_files::ErrorOf([&] { CheckScene(base); }), "no error");
  Scene far = base;
  far.camera.distance = 6;
  EXPECT_THAT(test_files::ErrorOf([&] { Cell cell(far); }),
              ::testing::HasSubstr("camera.distance_mm: 6000 is out of range; allowed"));
  Scene short_settle = base;
  short_settle.physics.settle_max = 0.02;
  EXPECT_THAT(
      test_files::ErrorOf([&] { Cell cell(short_settle); }),
      ::testing::HasSubstr("physics.settle_max_s: 0.02 s: settling ends before one window"));
}

TEST(Scene, MissingFilesAreNamed) {
  EXPECT_THROW(LoadScene("/nonexistent/scene.yaml"), InputError);
  EXPECT_ERROR("part:\n  shape: mesh\n  mesh: nothere.stl\n",
               R"(^bad\.yaml:3: part\.mesh: mesh file 'nothere\.stl' not found)");
  EXPECT_ERROR("part:\n  shape: mesh\n",
               R"(part\.mesh: part\.shape is mesh but no mesh file is named)");
}

TEST(Scene, ImpossibleTiltNamesTheLimitOfTheHole) {
  EXPECT_ERROR(
      "tilt:\n  max_deg: 25\n",
      R"(^bad\.yaml:2: tilt\.max_deg: 25 is impossible: a 10 x 30 mm part in a 14 mm hole 15 mm deep leans at most 15\.\d deg; allowed \[0, 15\.\d\])");
  EXPECT_ERROR("tilt:\n  min_deg: 9\n  max_deg: 5\n", R"(tilt\.min_deg: 9 is above max_deg 5)");
  // no tilted parts: any range is fine
  EXPECT_EQ(ErrorOf("tilt:\n  fraction: 0\n  max_deg: 40\n"), "no error");
}

TEST(Scene, GeometryThatCannotWorkIsRefused) {
  EXPECT_ERROR(
      "tray:\n  hole_diameter_mm: 10\n",
      R"(tray\.hole_diameter_mm: 10 leaves no clearance for a 10 mm part; allowed \[10\.2, 22\])");
  EXPECT_ERROR("tray:\n  pitch_mm: 15\n", R"(tray\.pitch_mm: 15 leaves walls under 2 mm)");
  EXPECT_ERROR("tray:\n  hole_depth_mm: 21\n",
               R"(tray\.hole_depth_mm: 21 leaves a floor under 2 mm)");
  EXPECT_ERROR("part:\n  length_mm: 16\n",
               R"(part\.length_mm: a part 16 mm long stands less than 3 mm out)");
  EXPECT_ERROR(
      "part:\n  diameter_mm: 12\ntray:\n  hole_diameter_mm: 16\ngripper:\n  opening_mm: 12.5\n",
      R"(^bad\.yaml:6: gripper\.opening_mm: 12\.5 does not open over a 12 mm part)");
  EXPECT_ERROR("physics:\n  timestep_ms: 3\n",
               R"(physics\.contact_timeconst_ms: 4 is below twice the timestep; allowed >= 6)");
}

TEST(Scene, TheStereoModelsWindowsNeedACentrePixel) {
  EXPECT_EQ(ErrorOf("camera:\n  depth_model: stereo\n"), "no error");
  EXPECT_ERROR(
      "camera:\n  stereo:\n    window_px: 8\n",
      R"(^bad\.yaml:3: camera\.stereo\.window_px: 8 has no centre pixel; allowed: odd values in \[3, 21\])");
  EXPECT_ERROR("camera:\n  stereo:\n    normalise_px: 4\n",
               R"(camera\.stereo\.normalise_px: 4 has no centre pixel)");
  EXPECT_ERROR("camera:\n  depth_model: sgm\n", R"(camera\.depth_model: .*ideal, d415, stereo)");
  EXPECT_ERROR(
      "camera:\n  noise:\n    correlation_px: 10\n",
      R"(^bad\.yaml:3: camera\.noise\.correlation_px: 10 has no centre pixel; allowed: odd values in \[1, 31\])");
  EXPECT_ERROR("camera:\n  noise:\n    correlation_px: 33\n",
               R"(camera\.noise\.correlation_px: 33 .*\[1, 31\])");
  EXPECT_ERROR(
      "camera:\n  noise:\n    window_px: 4\n",
      R"(^bad\.yaml:3: camera\.noise\.window_px: 4 has no centre pixel; allowed: odd values in \[1, 21\])");
  EXPECT_ERROR("camera:\n  noise:\n    texture_px: 60\n",
               R"(camera\.noise\.texture_px: 60 .*\[0, 50\])");
  EXPECT_ERROR(
      "perception:\n  sensor:\n    window_px: 8\n",
      R"(^bad\.yaml:3: perception\.sensor\.window_px: 8 has no centre pixel; allowed: odd whole numbers in \[1, 31\], or auto)");
  EXPECT_ERROR("perception:\n  sensor:\n    window_px: 4.5\n",
               R"(perception\.sensor\.window_px: 4\.5 has no centre pixel)");
  EXPECT_ERROR("perception:\n  sensor:\n    window_px: 33\n",
               R"(perception\.sensor\.window_px: 33 .*\[1, 31\])");
}

TEST(Scene, OccupancyListsAreChecked) {
  EXPECT_ERROR("occupancy:\n  empty: [[8, 0]]\n",
               R"(occupancy\.empty: hole \[8, 0\] is outside the tray; rows 0-7, cols 0-7)");
  EXPECT_ERROR("occupancy:\n  filled: [[1, 1], [1, 1]]\n",
               R"(occupancy\.filled: hole \[1, 1\] is listed twice)");
  EXPECT_ERROR("occupancy:\n  fill_fraction: 0.5\n  filled: [[1, 1]]\n",
               R"(occupancy\.fill_fraction: give either)");
  EXPECT_ERROR(
      "occupancy:\n  position_jitter_mm: 3\n",
      R"(occupancy\.position_jitter_mm: 3 would push parts into the hole wall; allowed \[0, 1\.7\])");
}

TEST(Scene, CameraMustSeeTheWholeTray) {
  EXPECT_ERROR("camera:\n  distance_mm: 150\n",
               R"(^bad\.yaml:1: camera: the tray is not wholly in view)");
  EXPECT_ERROR("camera:\n  zfar_mm: 200\n  znear_mm: 300\n",
               R"(camera\.zfar_mm: must be beyond znear_mm)");
  EXPECT_ERROR("camera:\n  depth_unit_mm: 0.01\n",
               R"(camera\.depth_unit_mm: a 16-bit depth\.png cannot hold zfar 2000 mm)");
}

TEST(Scene, RobotMustReachEveryHole) {
  EXPECT_ERROR(
      "robot:\n  base_position_mm: [-500, 0, -22]\n",
      R"(^bad\.yaml:2: robot\.base_position_mm: hole \[\d, \d\] is out of the arm's reach: target is \d+\.\d mm from the J1 axis)");
  EXPECT_ERROR("robot:\n  column_height_mm: 400\n",
               R"(robot\.column_height_mm: the finger tips travel from)");
}

TEST(Scene, TheDropOffAndTheCarryingHeightMustBeWithinReach) {
  EXPECT_ERROR(
      "pick:\n  dropoff_mm: [600, 0, 60]\n",
      R"(^bad\.yaml:2: pick\.dropoff_mm: the drop-off at the carrying height 60 mm is out of the arm's reach: target is \d+\.\d mm from the J1 axis)");
  EXPECT_ERROR("pick:\n  dropoff_mm: [-50, -200, 400]\n",
               R"(pick\.dropoff_mm: .* outside the Z stroke)");
  // the quill lifts the finger tips to 143 mm; the part tops stand at 15 mm and it hangs 18 mm
  EXPECT_ERROR(
      "pick:\n  travel_clearance_mm: 150\n",
      R"(pick\.travel_clearance_mm: 150 would carry the part higher than the quill lifts .*; allowed \[1, 110\])");
}

TEST(Scene, AHoleBothFilledAndEmptyNamesBothLines) {
  using ::testing::HasSubstr;
  EXPECT_THAT(
      ErrorOf("occupancy:\n  filled:\n    - [1, 2]\n    - [3, 3]\n  empty:\n    - [0, 0]\n    - "
              "[3, 3]\n"),
      HasSubstr("bad.yaml:7: occupancy.empty: hole [3, 3] is in both occupancy.filled (line 4) and "
                "occupancy.empty (line 7); a hole is either filled or empty"));
  EXPECT_THAT(
      ErrorOf("occupancy:\n  empty:\n    - [1, 1]\n    - [2, 2]\n    - [1, 1]\n"),
      HasSubstr("bad.yaml:5: occupancy.empty: hole [1, 1] is listed twice (first on line 3)"));
  EXPECT_EQ(ErrorOf("occupancy:\n  filled: [[1, 2]]\n  empty: [[2, 1]]\n"), "no error");
}

TEST(Scene, RepeatedKeysAndSecondDocumentsAreRefused) {
  using ::testing::HasSubstr;
  EXPECT_THAT(ErrorOf("seed: 1\nseed: 7\n"),
              HasSubstr("bad.yaml:2: seed: duplicate key; first given on line 1"));
  // a second tray section with bad values is not skipped
  EXPECT_THAT(ErrorOf("tray:\n  rows: 4\nseed: 3\ntray:\n  rows: 900\n  colour: red\n"),
              HasSubstr("bad.yaml:4: tray: duplicate key; first given on line 1"));
  EXPECT_THAT(ErrorOf("tray:\n  rows: 4\n  pitch_mm: 24\n  rows: 5\n"),
              HasSubstr("bad.yaml:4: tray.rows: duplicate key; first given on line 2"));
  EXPECT_THAT(ErrorOf("seed: 1\n---\nseed: 2\n"), HasSubstr("bad.yaml:2: a second YAML document"));
}

TEST(Scene, ASceneThatIsNoRegularFileIsRefused) {
  using ::testing::HasSubstr;
  const std::string dir = (std::filesystem::temp_directory_path() / "traytwin_scene_dir").string();
  std::filesystem::create_directories(dir);
  EXPECT_THAT(test_files::ErrorWithoutBlocking(dir, [&] { LoadScene(dir); }),
              HasSubstr("traytwin_scene_dir: not a regular file (a directory)"));
  EXPECT_THAT(
      test_files::ErrorWithoutBlocking(dir, [&] { LoadSceneWithOverrides(dir, {}, "cell 1"); }),
      HasSubstr("traytwin_scene_dir: not a regular file (a directory)"));
  const std::string fifo = test_files::MakeFifo("scene.yaml");
  ASSERT_FALSE(fifo.empty());
  EXPECT_THAT(test_files::ErrorWithoutBlocking(fifo, [&] { LoadScene(fifo); }),
              HasSubstr("not a regular file (a FIFO)"));
}

TEST(Scene, OverridesOfAFileWithARepeatedKeyAreRefused) {
  const std::string file =
      (std::filesystem::temp_directory_path() / "traytwin_scene_repeated.yaml").string();
  std::ofstream(file) << "seed: 1\ntray:\n  rows: 4\n  rows: 6\n";
  try {
    LoadSceneWithOverrides(file, {{"seed", "3"}}, "sweep.yaml, cell 0");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(),
                ::testing::HasSubstr("cell 0:4: tray.rows: duplicate key; first given on line 3"));
  }
}

TEST(Scene, MessagesQuoteOnlyAnExcerptOfALongValue) {
  const std::string junk(3000, 'q');
  const std::string rows = ErrorOf("tray:\n  rows: " + junk + "\n");
  EXPECT_THAT(rows, ::testing::HasSubstr("bad.yaml:2: tray.rows: expected a whole number, got '" +
                                         std::string(40, 'q') + "...'"));
  EXPECT_LT(rows.size(), 150u) << rows;
  const std::string mesh = ErrorOf("part:\n  shape: mesh\n  mesh: " + junk + ".stl\n");
  EXPECT_THAT(mesh, ::testing::HasSubstr("bad.yaml:3: part.mesh: mesh file 'qqq"));
  // the path around it depends on the scratch directory; the junk is cut to a 120-character excerpt
  EXPECT_THAT(mesh, ::testing::Not(::testing::HasSubstr(std::string(121, 'q')))) << mesh;
}

TEST(Scene, SeedAndDefaultsOfAnEmptyFile) {
  const Scene s = LoadSceneText("", "empty.yaml");
  EXPECT_EQ(SaveScene(s), SaveScene(Scene{}));
}

}  // namespace
}  // namespace traytwin::sim

#pragma once
// The committed fixture frames (tests/fixtures/: `traytwin render` of the default scene with the
// arguments tests/fixtures/fixtures.sh names, kept byte for byte what the simulator renders by
// tests/fixture_check.sh) and perception set up for them as the default scene sets it up,
// without the simulator: the scene has no `perception:` section, its camera is a D415 (the sensor
// options' auto values) and its gripper the default pads.

#include <string>

#include "io/frame_io.h"
#include "io/ground_truth_io.h"
#include "io/tray_prior_io.h"
#include "perception/pipeline.h"
#include "perception/sensor_noise.h"

namespace traytwin::perception::test_fixture {

struct FixtureFrame {
  Frame frame;
  TrayPrior tray;
  GroundTruth truth;
  /// The default scene's part, a 10 mm x 30 mm cylinder (scenes/default.yaml: diameter_mm,
  /// length_mm); the fixture's files do not carry it.
  PartModel part{PartDims{0.005, 0.030}, {}};
  GripperShape gripper;
  /// The noise perception assumes for the camera, a D415's, with the frame's depth unit.
  DepthNoise noise;
  uint64_t seed = 1;
};

inline FixtureFrame ReadFixture(const std::string& name = "default_seed1") {
  const std::string dir = std::string(TRAYTWIN_SOURCE_DIR) + "/tests/fixtures/" + name;
  FixtureFrame f;
  f.frame = io::ReadFrame(dir);
  f.tray = io::ReadTrayPrior(dir + "/tray.json");
  f.truth = io::ReadGroundTruth(dir + "/gt.json", &f.tray);
  f.noise.depth_unit = f.frame.camera.depth_scale;
  return f;
}

}  // namespace traytwin::perception::test_fixture

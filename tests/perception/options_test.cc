// Perception's options are checked in code against the schema's ranges, not only when a scene
// file is read.

#include "perception/options.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "perception/pipeline.h"

namespace traytwin::perception {
namespace {

TEST(PerceptionOptions, TheDefaultsAndThePapersPresetAreValid) {
  EXPECT_FALSE(PerceptionOptions{}.Validate()) << PerceptionOptions{}.Validate().Message();
  PerceptionOptions paper;
  paper.thresholds = ThresholdPreset::kPaper;
  EXPECT_FALSE(paper.Validate());
}

TEST(PerceptionOptions, AFieldOutOfRangeIsNamedRelativeToThePerceptionSection) {
  PerceptionOptions o;
  o.icp.max_iterations = 0;
  const yaml::FieldError e = o.Validate();
  EXPECT_EQ(e.key, "icp.max_iterations");
  EXPECT_NE(e.why.find("is out of range; allowed ["), std::string::npos) << e.why;
}

TEST(PerceptionOptions, AMatchingWindowWithoutACentrePixelIsRefused) {
  PerceptionOptions o;
  o.sensor.window_px = 9;
  EXPECT_FALSE(o.Validate());
  o.sensor.window_px = 8;
  EXPECT_EQ(o.Validate().key, "sensor.window_px");
}

TEST(PerceptionOptions, TheTraysFractionsAreCheckedTogether) {
  PerceptionOptions o;
  o.tray.localisation.min_plane_fraction = 0.998;  // above the 99.73 % a 3-sigma band holds
  EXPECT_EQ(o.Validate().key, "tray.localisation.min_plane_fraction");
}

TEST(PerceptionOptions, ThePipelineAndTheDetectorsRefuseInvalidOptions) {
  PerceptionOptions o;
  o.icp.max_iterations = 0;
  try {
    Pipeline pipeline(o, PartModel{}, GripperShape{});
    FAIL() << "a pipeline was built with no ICP iterations";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(
        std::string(e.what()).rfind("PerceptionOptions: icp.max_iterations: 0 is out of range", 0),
        0u)
        << e.what();
  }
  ClassicalDetectorOptions blobs;
  blobs.min_area_ratio = -1;  // a blob smaller than nothing
  EXPECT_THROW(MakeClassicalDetector(blobs, PartDims{}, 0.01), std::invalid_argument);
  OracleDetectorOptions oracle;
  oracle.miss_rate = -0.1;
  EXPECT_THROW(MakeOracleDetector(oracle, GroundTruth{}, 1), std::invalid_argument);
}

}  // namespace
}  // namespace traytwin::perception

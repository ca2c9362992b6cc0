#include "sim/depth_sensor.h"

#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/core/utility.hpp>

namespace traytwin::sim {
namespace {

constexpr double kFx = 937.8;  // the default camera

struct Stats {
  double mean = 0, stddev = 0, missing = 0;
};

Stats Measure(const cv::Mat& raw, double unit, cv::Rect roi) {
  double sum = 0, sum2 = 0;
  int n = 0, missing = 0;
  for (int r = roi.y; r < roi.y + roi.height; ++r) {
    for (int c = roi.x; c < roi.x + roi.width; ++c) {
      const uint16_t v = raw.at<uint16_t>(r, c);
      if (v == 0) {
        ++missing;
        continue;
      }
      sum += v * unit;
      sum2 += std::pow(v * unit, 2);
      ++n;
    }
  }
  Stats s;
  s.mean = sum / n;
  s.stddev = std::sqrt(sum2 / n - s.mean * s.mean);
  s.missing = double(missing) / roi.area();
  return s;
}

CameraConfig D415() {
  CameraConfig c;
  c.depth_model = DepthModel::kD415;
  return c;
}

TEST(DepthSensor, IdealModelOnlyQuantises) {
  CameraConfig cam = D415();
  cam.depth_model = DepthModel::kIdeal;
  cv::Mat z(8, 8, CV_32FC1, cv::Scalar(0.81234f));
  z.at<float>(0, 0) = 0;       // nothing hit
  z.at<float>(0, 1) = 7.0f;    // beyond the 16-bit range at 0.1 mm
  const cv::Mat raw = SimulateDepth(z, cv::Mat(8, 8, CV_8UC3, cv::Scalar::all(0)), cam, kFx, 1);
  EXPECT_EQ(raw.at<uint16_t>(3, 3), 8123);
  EXPECT_EQ(raw.at<uint16_t>(0, 0), 0);
  EXPECT_EQ(raw.at<uint16_t>(0, 1), 0);
}

TEST(DepthSensor, AxialNoiseAtOneMetreMatchesTheStereoFormula) {
  const CameraConfig cam = D415();
  for (float z0 : {1.0f, 1.5f}) {
    const cv::Mat z(400, 400, CV_32FC1, cv::Scalar(z0));
    const cv::Mat raw = SimulateDepth(z, cv::Mat(400, 400, CV_8UC3, cv::Scalar::all(200)), cam, kFx, 3);
    const Stats s = Measure(raw, cam.depth_unit, cv::Rect(10, 10, 380, 380));
    const double expected = StereoDepthSigma(z0, kFx, cam.noise);
    EXPECT_NEAR(expected, z0 * z0 * 1.551e-3, 0.001e-3);  // 0.08 px / (937.8 px * 55 mm)
    EXPECT_NEAR(s.stddev, expected, 0.2 * expected) << "at " << z0 << " m";
    EXPECT_NEAR(s.mean, z0, 0.1e-3);  // unbiased
    EXPECT_EQ(s.missing, 0.0);        // bright and flat: no dropout
  }
}

TEST(DepthSensor, DarkSurfacesLoseDepthAtTheConfiguredRate) {
  const CameraConfig cam = D415();
  const cv::Mat z(300, 300, CV_32FC1, cv::Scalar(1.0f));
  const cv::Mat black(300, 300, CV_8UC3, cv::Scalar::all(0));
  const Stats s = Measure(SimulateDepth(z, black, cam, kFx, 4), cam.depth_unit, cv::Rect(5, 5, 290, 290));
  EXPECT_NEAR(s.missing, cam.noise.dark_dropout, 0.01);
  // half the threshold luminance: half the rate
  const cv::Mat grey(300, 300, CV_8UC3, cv::Scalar::all(0.5 * cam.noise.dark_luminance * 255));
  const Stats g = Measure(SimulateDepth(z, grey, cam, kFx, 4), cam.depth_unit, cv::Rect(5, 5, 290, 290));
  EXPECT_NEAR(g.missing, 0.5 * cam.noise.dark_dropout, 0.015);
}

TEST(DepthSensor, EdgesLoseDepth) {
  CameraConfig cam = D415();
  cam.noise.lateral_px = 0;
  cv::Mat z(200, 200, CV_32FC1, cv::Scalar(1.0f));
  z(cv::Rect(100, 0, 100, 200)).setTo(0.98f);  // a 20 mm step at column 100
  const cv::Mat raw = SimulateDepth(z, cv::Mat(200, 200, CV_8UC3, cv::Scalar::all(200)), cam, kFx, 5);
  const Stats edge = Measure(raw, cam.depth_unit, cv::Rect(99, 0, 2, 200));
  const Stats flat = Measure(raw, cam.depth_unit, cv::Rect(20, 0, 60, 200));
  EXPECT_NEAR(edge.missing, cam.noise.edge_dropout, 0.06);
  EXPECT_EQ(flat.missing, 0.0);
}

TEST(DepthSensor, SameSeedSameImageWhateverTheThreadCount) {
  const CameraConfig cam = D415();
  cv::Mat z(240, 320, CV_32FC1);
  cv::randu(z, 0.5, 1.5);
  cv::Mat rgb(240, 320, CV_8UC3);
  cv::randu(rgb, 0, 255);
  const int threads = cv::getNumThreads();
  cv::setNumThreads(1);
  const cv::Mat one = SimulateDepth(z, rgb, cam, kFx, 11);
  cv::setNumThreads(4);
  const cv::Mat four = SimulateDepth(z, rgb, cam, kFx, 11);
  cv::setNumThreads(threads);
  EXPECT_EQ(cv::norm(one, four, cv::NORM_INF), 0);
  const cv::Mat other = SimulateDepth(z, rgb, cam, kFx, 12);
  EXPECT_GT(cv::norm(one, other, cv::NORM_INF), 0);
}

}  // namespace
}  // namespace traytwin::sim

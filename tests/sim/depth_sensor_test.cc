#include "sim/depth_sensor.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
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
  z.at<float>(0, 0) = 0;     // nothing hit
  z.at<float>(0, 1) = 7.0f;  // beyond the 16-bit range at 0.1 mm
  const cv::Mat raw = SimulateDepth(z, cv::Mat(8, 8, CV_8UC3, cv::Scalar::all(0)), cam, kFx, 1);
  EXPECT_EQ(raw.at<uint16_t>(3, 3), 8123);
  EXPECT_EQ(raw.at<uint16_t>(0, 0), 0);
  EXPECT_EQ(raw.at<uint16_t>(0, 1), 0);
}

TEST(DepthSensor, AxialNoiseAtOneMetreMatchesTheStereoFormula) {
  const CameraConfig cam = D415();
  for (float z0 : {1.0f, 1.5f}) {
    const cv::Mat z(400, 400, CV_32FC1, cv::Scalar(z0));
    const cv::Mat raw =
        SimulateDepth(z, cv::Mat(400, 400, CV_8UC3, cv::Scalar::all(200)), cam, kFx, 3);
    const Stats s = Measure(raw, cam.depth_unit, cv::Rect(10, 10, 380, 380));
    const double expected = StereoDepthSigma(z0, kFx, cam.noise);
    EXPECT_NEAR(expected, z0 * z0 * 1.551e-3, 0.001e-3);  // 0.08 px / (937.8 px * 55 mm)
    EXPECT_NEAR(s.stddev, expected, 0.2 * expected) << "at " << z0 << " m";
    EXPECT_NEAR(s.mean, z0, 0.1e-3);  // unbiased
    // bright and flat: only the matcher's dropout on any surface (binomial sd 0.0006)
    EXPECT_NEAR(s.missing, cam.noise.dropout, 0.005);
  }
}

// Correlation of the depth of samples `lag` pixels apart along rows, about the plane's depth.
double RowCorrelation(const cv::Mat& raw, double unit, double z0, int lag) {
  double ab = 0, aa = 0, bb = 0;
  for (int r = 0; r < raw.rows; ++r) {
    for (int c = 0; c + lag < raw.cols; ++c) {
      const uint16_t u = raw.at<uint16_t>(r, c), v = raw.at<uint16_t>(r, c + lag);
      if (!u || !v) continue;
      const double a = u * unit - z0, b = v * unit - z0;
      ab += a * b, aa += a * a, bb += b * b;
    }
  }
  return ab / std::sqrt(aa * bb);
}

TEST(DepthSensor, NeighboursShareTheirNoiseOverTheCorrelationWindow) {
  CameraConfig cam = D415();
  cam.noise.lateral_px = 0;
  const float z0 = 1.0f;
  const cv::Mat z(800, 800, CV_32FC1, cv::Scalar(z0));
  const cv::Mat grey(800, 800, CV_8UC3, cv::Scalar::all(200));
  for (int side : {1, 5, 11}) {
    cam.noise.correlation_px = side;
    const cv::Mat raw = SimulateDepth(z, grey, cam, kFx, 21);
    // a box window of side W shares 1 - k / W of the noise of samples k apart; 0 beyond W.
    // 800 x 800 samples hold about 5 000 independent windows of 11 x 11: a standard error of
    // the estimate near 0.015
    for (int lag : {1, 4, 8, 12}) {
      EXPECT_NEAR(RowCorrelation(raw, cam.depth_unit, z0, lag),
                  std::max(0.0, 1.0 - double(lag) / side), 0.05)
          << "window " << side << ", lag " << lag;
    }
    // the noise each sample has stays Intel's formula
    const Stats s = Measure(raw, cam.depth_unit, cv::Rect(10, 10, 780, 780));
    EXPECT_NEAR(s.stddev, StereoDepthSigma(z0, kFx, cam.noise),
                0.2 * StereoDepthSigma(z0, kFx, cam.noise));
  }
}

TEST(DepthSensor, NearerSurfacesAreWidenedByTheFatteningWidth) {
  CameraConfig cam = D415();
  cam.noise.lateral_px = cam.noise.subpixel_px = cam.noise.dropout = cam.noise.edge_dropout = 0;
  cv::Mat z(300, 200, CV_32FC1, cv::Scalar(1.0f));
  z(cv::Rect(100, 0, 100, 300)).setTo(0.98f);  // a nearer surface from column 100 on
  const cv::Mat grey(300, 200, CV_8UC3, cv::Scalar::all(200));
  for (double width : {0.0, 0.4, 1.5, 3.0}) {
    cam.noise.fattening_px = width;
    const cv::Mat raw = SimulateDepth(z, grey, cam, kFx, 22);
    long widened = 0;
    for (int r = 0; r < raw.rows; ++r) {
      for (int c = 0; c < 100; ++c) widened += raw.at<uint16_t>(r, c) == 9800;
      for (int c = 100; c < 200; ++c)
        ASSERT_EQ(raw.at<uint16_t>(r, c), 9800);  // the nearer side keeps its depth
    }
    // a column of 300 pixels a ring: binomial standard error under 0.03 px
    EXPECT_NEAR(double(widened) / raw.rows, width, 0.1) << "width " << width;
    // nothing beyond the last ring
    for (int r = 0; r < raw.rows; ++r) {
      for (int c = 0; c < 100 - static_cast<int>(std::ceil(width)); ++c)
        ASSERT_EQ(raw.at<uint16_t>(r, c), 10000);
    }
  }
}

// A matcher's window over a small raised square: a step of less than 2 px of disparity is
// blended (the square reads its window's mean disparity), a larger one is resolved, and a plane
// blended over the window stays where it is.
TEST(DepthSensor, AWindowBlendsAStepItCannotResolveAndKeepsOneItCan) {
  CameraConfig cam = D415();
  cam.noise.subpixel_px = cam.noise.lateral_px = cam.noise.dropout = 0;
  cam.noise.edge_dropout = cam.noise.dark_dropout = 0;
  cam.noise.window_px = 11;
  const cv::Mat grey(61, 61, CV_8UC3, cv::Scalar::all(200));
  const double fb = kFx * cam.noise.baseline;
  for (double top : {0.985, 0.9}) {
    cv::Mat z(61, 61, CV_32FC1, cv::Scalar(1.0f));
    z(cv::Rect(26, 26, 9, 9))
        .setTo(static_cast<float>(top));  // a 9 x 9 px square centred at (30, 30)
    const cv::Mat raw = SimulateDepth(z, grey, cam, kFx, 3);
    const double centre = raw.at<uint16_t>(30, 30) * cam.depth_unit;
    const double step_px = fb / top - fb / 1.0;
    if (step_px < 2) {
      // 81 of the window's 121 pixels on the square (0.78 px above the plane at 1 m)
      const double expected = fb / ((81 * fb / top + 40 * fb / 1.0) / 121);
      EXPECT_NEAR(centre, expected, cam.depth_unit) << "step " << step_px << " px";
      EXPECT_GT(centre, top + 0.004);
    } else {
      // 5.7 px: the matcher tells the two surfaces apart
      EXPECT_NEAR(centre, top, cam.depth_unit) << "step " << step_px << " px";
      EXPECT_NEAR(raw.at<uint16_t>(30, 24) * cam.depth_unit, 1.0, cam.depth_unit);
    }
    // the plane beyond the window's reach of the square is the plane
    EXPECT_NEAR(raw.at<uint16_t>(30, 10) * cam.depth_unit, 1.0, cam.depth_unit);
  }
  // edge fattening widens only the steps the matcher resolves: the window blends the others
  cam.noise.fattening_px = 3;
  for (double top : {0.985, 0.9}) {
    cv::Mat z(61, 61, CV_32FC1, cv::Scalar(1.0f));
    z(cv::Rect(26, 26, 9, 9)).setTo(static_cast<float>(top));
    const double beside = SimulateDepth(z, grey, cam, kFx, 3).at<uint16_t>(30, 24) * cam.depth_unit;
    if (top > 0.95) {
      EXPECT_GT(beside, top + 0.004) << "blended, not widened";
    } else {
      EXPECT_NEAR(beside, top, cam.depth_unit) << "widened by 2 of its 3 px";
    }
  }
  cam.noise.fattening_px = 0;
  // a tilted plane, with no depth edge within any window, is left as it is (a smooth surface's
  // mean over the window is its centre's)
  cv::Mat tilted(61, 61, CV_32FC1);
  for (int r = 0; r < 61; ++r) {
    for (int c = 0; c < 61; ++c)
      tilted.at<float>(r, c) = static_cast<float>(fb / (fb / 1.0 + 0.02 * c));
  }
  const cv::Mat raw = SimulateDepth(tilted, grey, cam, kFx, 3);
  EXPECT_NEAR(raw.at<uint16_t>(30, 30) * cam.depth_unit, tilted.at<float>(30, 30), cam.depth_unit);
}

TEST(DepthSensor, TheWindowsTextureWeighsItsPixelsUnevenly) {
  CameraConfig cam = D415();
  cam.noise.subpixel_px = cam.noise.lateral_px = cam.noise.dropout = 0;
  cam.noise.edge_dropout = cam.noise.dark_dropout = 0;
  cam.noise.window_px = 11;
  cam.noise.texture_px = 6;
  const cv::Mat grey(61, 61, CV_8UC3, cv::Scalar::all(200));
  cv::Mat z(61, 61, CV_32FC1, cv::Scalar(1.0f));
  z(cv::Rect(26, 26, 9, 9)).setTo(0.985f);
  // the centre's reading moves from seed to seed (where the dots fall), always between the two
  // surfaces; over many seeds its mean is near the even weighting's
  double sum = 0, lo = INFINITY, hi = -INFINITY;
  const int seeds = 200;
  for (int seed = 1; seed <= seeds; ++seed) {
    const double v = SimulateDepth(z, grey, cam, kFx, seed).at<uint16_t>(30, 30) * cam.depth_unit;
    EXPECT_GE(v, 0.985 - cam.depth_unit);
    EXPECT_LE(v, 1.0 + cam.depth_unit);
    sum += v;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  EXPECT_GT(hi - lo, 0.003);  // the 15 mm step shared out anew each frame
  const double fb = kFx * cam.noise.baseline;
  const double even = fb / ((81 * fb / 0.985 + 40 * fb / 1.0) / 121);
  // the share of the square's weight varies by about its own size over (121 / 36) dots: the
  // mean of 200 frames lies within a millimetre of the even weighting's
  EXPECT_NEAR(sum / seeds, even, 1e-3);
}

TEST(DepthSensor, MatcherDropoutFallsOnAnySurface) {
  CameraConfig cam = D415();
  cam.noise.dropout = 0.2;
  const cv::Mat z(300, 300, CV_32FC1, cv::Scalar(1.0f));
  const Stats s =
      Measure(SimulateDepth(z, cv::Mat(300, 300, CV_8UC3, cv::Scalar::all(200)), cam, kFx, 23),
              cam.depth_unit, cv::Rect(5, 5, 290, 290));
  EXPECT_NEAR(s.missing, 0.2, 0.01);
}

TEST(DepthSensor, DarkSurfacesLoseDepthAtTheConfiguredRate) {
  CameraConfig cam = D415();
  cam.noise.dropout = 0;
  cam.noise.dark_dropout = 0.3;
  const cv::Mat z(300, 300, CV_32FC1, cv::Scalar(1.0f));
  const cv::Mat black(300, 300, CV_8UC3, cv::Scalar::all(0));
  const Stats s =
      Measure(SimulateDepth(z, black, cam, kFx, 4), cam.depth_unit, cv::Rect(5, 5, 290, 290));
  EXPECT_NEAR(s.missing, cam.noise.dark_dropout, 0.01);
  // half the threshold luminance: half the rate
  const cv::Mat grey(300, 300, CV_8UC3, cv::Scalar::all(0.5 * cam.noise.dark_luminance * 255));
  const Stats g =
      Measure(SimulateDepth(z, grey, cam, kFx, 4), cam.depth_unit, cv::Rect(5, 5, 290, 290));
  EXPECT_NEAR(g.missing, 0.5 * cam.noise.dark_dropout, 0.015);
}

TEST(DepthSensor, EdgesLoseDepth) {
  CameraConfig cam = D415();
  cam.noise.lateral_px = cam.noise.dropout = cam.noise.fattening_px = 0;
  cam.noise.edge_dropout = 0.5;
  cv::Mat z(200, 200, CV_32FC1, cv::Scalar(1.0f));
  z(cv::Rect(100, 0, 100, 200)).setTo(0.98f);  // a 20 mm step at column 100
  const cv::Mat raw =
      SimulateDepth(z, cv::Mat(200, 200, CV_8UC3, cv::Scalar::all(200)), cam, kFx, 5);
  const Stats edge = Measure(raw, cam.depth_unit, cv::Rect(99, 0, 2, 200));
  const Stats flat = Measure(raw, cam.depth_unit, cv::Rect(20, 0, 60, 200));
  EXPECT_NEAR(edge.missing, cam.noise.edge_dropout, 0.06);
  EXPECT_EQ(flat.missing, 0.0);
}

TEST(DepthSensor, SameSeedSameImageWhateverTheThreadCount) {
  // the defaults, and shared noise, fattening and dropout everywhere as the fitted model has
  CameraConfig fitted = D415();
  fitted.noise.correlation_px = 11;
  fitted.noise.fattening_px = 1.5;
  fitted.noise.dropout = 0.1;
  fitted.noise.window_px = 11;
  fitted.noise.texture_px = 6;
  for (const CameraConfig& cam : {D415(), fitted}) {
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
}

TEST(DepthSensor, MissingOrNaNDepthStaysMissingAndIsNeverWidenedIntoNaN) {
  CameraConfig cam = D415();
  cam.noise.correlation_px = 11;
  cam.noise.fattening_px = 2;
  cam.noise.window_px = 11;
  cam.noise.texture_px = 6;
  cv::Mat z(60, 60, CV_32FC1, cv::Scalar(1.0f));
  z(cv::Rect(0, 0, 30, 60)).setTo(std::numeric_limits<float>::quiet_NaN());
  z(cv::Rect(30, 0, 10, 60)).setTo(0.0f);
  const cv::Mat raw = SimulateDepth(z, cv::Mat(60, 60, CV_8UC3, cv::Scalar::all(200)), cam, kFx, 7);
  for (int r = 0; r < 60; ++r) {
    for (int c = 0; c < 60; ++c) {
      const uint16_t v = raw.at<uint16_t>(r, c);
      // the surface at 1 m, widened over what has no depth, or nothing: within 5 sigma of 1 m
      if (v) {
        ASSERT_NEAR(v * cam.depth_unit, 1.0, 5 * StereoDepthSigma(1.0, kFx, cam.noise))
            << r << ", " << c;
      }
      if (c < 36) {
        ASSERT_EQ(v, 0) << r << ", " << c;  // more than the widening from the surface
      }
    }
  }
}

}  // namespace
}  // namespace traytwin::sim

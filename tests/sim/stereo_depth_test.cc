// The stereo depth model's pieces without rendering: image formation, matching, registration.

#include "sim/stereo_depth.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <opencv2/core/utility.hpp>
#include <vector>

namespace traytwin::sim {
namespace {

constexpr double kFx = 937.8;  // the default camera

// The IR pair of a fronto-parallel plane at planar depth z; `lit` false: the projector is off.
struct PlanePair {
  cv::Mat left, right;  // 10-bit
  double disparity = 0;
};

PlanePair Plane(double z, const StereoConfig& st, cv::Size size, double albedo, uint64_t seed,
                bool lit = true) {
  const double cx = 0.5 * (size.width - 1);
  const cv::Mat depth(size, CV_32FC1, cv::Scalar(static_cast<float>(z)));
  const cv::Mat projector = lit ? depth : cv::Mat(size, CV_32FC1, cv::Scalar(0.0f));
  const DotPattern pattern(size, st.dot_spacing_px, st.dot_sigma_px);
  const IrView left{depth, cv::Mat(size, CV_32FC1, cv::Scalar(static_cast<float>(albedo))), 0.0};
  const IrView right{depth, left.albedo, st.baseline};
  const cv::Mat ls = IrSignal(left, projector, pattern, st, kFx, cx, seed + 2);
  const cv::Mat rs = IrSignal(right, projector, pattern, st, kFx, cx, seed + 3);
  const double gain = AutoExposure(ls, st);
  return {ExposeIr(ls, gain, st, seed), ExposeIr(rs, gain, st, seed + 1), kFx * st.baseline / z};
}

struct Errors {
  double bias = 0, median_abs = 0, fill = 0;
};

// Over the pixels right of the band the search range leaves unmatched, inside a margin.
Errors DisparityErrors(const cv::Mat& disparity, double truth, int first_column) {
  constexpr int kMargin = 10;
  std::vector<double> abs_error;
  double sum = 0;
  long total = 0;
  for (int r = kMargin; r < disparity.rows - kMargin; ++r) {
    for (int c = first_column + kMargin; c < disparity.cols - kMargin; ++c) {
      ++total;
      const float d = disparity.at<float>(r, c);
      if (!(d > 0)) continue;
      sum += d - truth;
      abs_error.push_back(std::fabs(d - truth));
    }
  }
  Errors e;
  e.fill = double(abs_error.size()) / total;
  if (abs_error.empty()) return e;
  e.bias = sum / abs_error.size();
  std::nth_element(abs_error.begin(), abs_error.begin() + abs_error.size() / 2, abs_error.end());
  e.median_abs = abs_error[abs_error.size() / 2];
  return e;
}

// 0.1 px is the bound; at 1 m it is 2 mm of depth, a fifth of the part
TEST(StereoMatcher, RecoversAKnownDisparityOnATexturedPlaneToATenthOfAPixel) {
  const StereoConfig st;
  // whole, half and other subpixel phases
  for (double z : {0.6, 0.8, 1.0, 1.2, 1.5, kFx * 0.055 / 52.0, kFx * 0.055 / 51.5}) {
    const PlanePair p = Plane(z, st, cv::Size(480, 200), 0.6, 7);
    const int lo = static_cast<int>(p.disparity) - 8;
    const Errors e =
        DisparityErrors(MatchStereo(p.left, p.right, lo, 16, st), p.disparity, lo + 16);
    SCOPED_TRACE("z " + std::to_string(z) + " m, disparity " + std::to_string(p.disparity));
    EXPECT_LT(std::fabs(e.bias), 0.1);
    EXPECT_LT(e.median_abs, 0.1);
    EXPECT_GT(e.fill, 0.9);
  }
}

TEST(StereoMatcher, ADarkSurfaceIsMatchedAsWellAsABrightOne) {
  // the normalisation stands for the census: a 7 % albedo keeps its texture
  const StereoConfig st;
  const PlanePair p = Plane(1.0, st, cv::Size(480, 200), 0.07, 11);
  const int lo = static_cast<int>(p.disparity) - 8;
  const Errors e = DisparityErrors(MatchStereo(p.left, p.right, lo, 16, st), p.disparity, lo + 16);
  EXPECT_LT(e.median_abs, 0.1);
  EXPECT_GT(e.fill, 0.9);
}

TEST(StereoMatcher, ASurfaceWithoutThePatternGetsNoDisparity) {
  // only ambient IR on a uniform surface: nothing but noise to match
  const StereoConfig st;
  const PlanePair p = Plane(1.0, st, cv::Size(480, 200), 0.6, 13, /*lit=*/false);
  const int lo = static_cast<int>(p.disparity) - 8;
  const Errors e = DisparityErrors(MatchStereo(p.left, p.right, lo, 16, st), p.disparity, lo + 16);
  EXPECT_LT(e.fill, 0.01);
}

TEST(StereoMatcher, TheSameImagesGiveTheSameDisparityWhateverTheThreadCount) {
  const StereoConfig st;
  const PlanePair p = Plane(0.9, st, cv::Size(480, 200), 0.5, 17);
  const int lo = static_cast<int>(p.disparity) - 8;
  // the machine's threads first: once limited to one, TBB keeps the limit
  const int threads = cv::getNumThreads();
  const cv::Mat many = MatchStereo(p.left, p.right, lo, 16, st);
  const PlanePair again_many = Plane(0.9, st, cv::Size(480, 200), 0.5, 17);
  cv::setNumThreads(1);
  const cv::Mat one = MatchStereo(p.left, p.right, lo, 16, st);
  const PlanePair again_one = Plane(0.9, st, cv::Size(480, 200), 0.5, 17);
  cv::setNumThreads(threads);
  EXPECT_EQ(cv::norm(one, many, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(again_one.left, again_many.left, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(again_one.right, again_many.right, cv::NORM_INF), 0.0);
}

TEST(StereoImages, ShotNoiseGrowsAsTheRootOfTheSignal) {
  StereoConfig st;
  st.read_noise_e = 0;
  for (double level : {0.1, 0.6}) {
    const cv::Mat signal(200, 200, CV_32FC1, cv::Scalar(static_cast<float>(level)));
    const cv::Mat dn = ExposeIr(signal, 1.0, st, 5);
    cv::Scalar mean, sd;
    cv::meanStdDev(dn, mean, sd);
    const double e_per_dn = st.full_well_e / 1023;
    // sqrt(electrons) in DN; the 12-bit normal table and the rounding leave a few percent
    EXPECT_NEAR(mean[0], level * 1023, 0.5);
    EXPECT_NEAR(sd[0], std::sqrt(level * st.full_well_e) / e_per_dn, 0.05 * sd[0]);
  }
}

TEST(StereoRegistration, DepthMovesToTheColourCameraAndStaysInTheSearchRange) {
  StereoConfig st;
  cv::Mat disparity(4, 200, CV_32FC1, cv::Scalar(51.6f));
  disparity.at<float>(1, 150) = 0;  // no match
  disparity.row(2).setTo(200.0f);   // beyond the 128 disparities searched
  const cv::Mat depth = DisparityToColourDepth(disparity, kFx, st, 1e-4);
  const double z = kFx * st.baseline / 51.6;
  // the colour camera is 15 mm right of the left imager: a column d * 15 / 55 to the left
  const int shift = static_cast<int>(std::lround(51.6 * st.color_offset / st.baseline));
  EXPECT_EQ(depth.at<uint16_t>(0, 100 - shift), static_cast<uint16_t>(std::lround(z / 1e-4)));
  EXPECT_EQ(depth.at<uint16_t>(0, 199), 0);  // no left-imager pixel lands there
  EXPECT_EQ(depth.at<uint16_t>(1, 150 - shift), 0);
  EXPECT_EQ(cv::countNonZero(depth.row(2)), 0);
}

}  // namespace
}  // namespace traytwin::sim

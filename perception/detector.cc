#include "perception/detector.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "common/errors.h"
#include "common/rng.h"

namespace traytwin::perception {
namespace {

class OracleDetector : public Detector {
 public:
  OracleDetector(const OracleDetectorOptions& options, const GroundTruth& truth, uint64_t seed)
      : options_(options), truth_(truth), seed_(seed) {}
  const char* name() const override { return "oracle"; }

  std::vector<Detection> Detect(const Frame& frame, const TrayPrior& tray) const override {
    if (frame.mask.empty()) {
      throw InputError("mask.png", 0, "", "the oracle detector needs the frame's instance mask");
    }
    const cv::Rect image(0, 0, frame.rgb.cols, frame.rgb.rows);
    std::vector<Detection> out;
    Rng rng(DeriveSeed(seed_, static_cast<uint64_t>(RngStream::kDetector)));
    double width_sum = 0, height_sum = 0;
    int boxes = 0;
    for (const PartTruth& t : truth_.parts) {
      const bool missed = rng.Uniform() < options_.miss_rate;
      const double jitter[4] = {rng.Normal(), rng.Normal(), rng.Normal(), rng.Normal()};
      const double scale = 1.0 + options_.scale_error * rng.Normal();
      if (t.bbox[0] < 0 || missed) continue;
      const double w = t.bbox[2] - t.bbox[0] + 1, h = t.bbox[3] - t.bbox[1] + 1;
      width_sum += w;
      height_sum += h;
      ++boxes;
      const double cx = 0.5 * (t.bbox[0] + t.bbox[2]), cy = 0.5 * (t.bbox[1] + t.bbox[3]);
      const int x0 = std::lround(cx - 0.5 * w * scale + options_.jitter_px * jitter[0]);
      const int y0 = std::lround(cy - 0.5 * h * scale + options_.jitter_px * jitter[1]);
      const int x1 = std::lround(cx + 0.5 * w * scale + options_.jitter_px * jitter[2]);
      const int y1 = std::lround(cy + 0.5 * h * scale + options_.jitter_px * jitter[3]);
      Detection d;
      d.box = cv::Rect(cv::Point(x0, y0), cv::Point(x1 + 1, y1 + 1)) & image;
      if (d.box.area() == 0) continue;
      d.score = 1.0;
      if (options_.masks) d.mask = frame.mask(d.box) == t.mask_id;
      out.push_back(std::move(d));
    }
    // false positives: boxes of a typical part's size anywhere over the tray
    const cv::Rect tray_box = cv::boundingRect(TrayImageRegion(frame, tray, 0.0));
    const int n_false = Poisson(options_.false_positives, rng);
    const int w = boxes ? std::lround(width_sum / boxes) : 10,
              h = boxes ? std::lround(height_sum / boxes) : 15;
    for (int i = 0; i < n_false && tray_box.area() > 0; ++i) {
      Detection d;
      // drawn one by one: the order of a call's arguments is the compiler's choice
      const int x = tray_box.x + static_cast<int>(rng.UniformInt(std::max(1, tray_box.width - w)));
      const int y = tray_box.y + static_cast<int>(rng.UniformInt(std::max(1, tray_box.height - h)));
      d.box = cv::Rect(x, y, w, h) & image;
      d.score = 0.5;
      out.push_back(std::move(d));
    }
    return out;
  }

 private:
  static int Poisson(double mean, Rng& rng) {
    // Knuth's method: fine for the few false boxes a frame has
    const double limit = std::exp(-mean);
    int k = 0;
    for (double p = rng.Uniform(); p > limit; p *= rng.Uniform()) ++k;
    return k;
  }
  OracleDetectorOptions options_;
  GroundTruth truth_;
  uint64_t seed_;
};

}  // namespace

cv::Mat TrayImageRegion(const Frame& frame, const TrayPrior& tray, double height) {
  const CameraIntrinsics& k = frame.camera.intrinsics;
  const Eigen::Isometry3d X_CT = frame.camera.X_WC.inverse() * tray.X_WT;
  const double hx = 0.5 * tray.cols * tray.pitch, hy = 0.5 * tray.rows * tray.pitch;
  std::vector<cv::Point> corners;
  for (double z : {0.0, height}) {
    for (double sx : {-1.0, 1.0}) {
      for (double sy : {-1.0, 1.0}) {
        const Eigen::Vector3d p_C = X_CT * Eigen::Vector3d(sx * hx, sy * hy, z);
        if (p_C.z() <= 0) continue;
        const Eigen::Vector2d px = k.Project(p_C);
        corners.emplace_back(std::lround(px.x()), std::lround(px.y()));
      }
    }
  }
  cv::Mat region(k.height, k.width, CV_8UC1, cv::Scalar(0));
  if (corners.size() >= 3) {
    std::vector<cv::Point> hull;
    cv::convexHull(corners, hull);
    cv::fillConvexPoly(region, hull, cv::Scalar(255));
  }
  return region;
}

double ExpectedPartArea(const Frame& frame, const TrayPrior& tray, const PartDims& part) {
  const Eigen::Isometry3d X_CT = frame.camera.X_WC.inverse() * tray.X_WT;
  const double z = std::max(1e-3, X_CT.translation().z());
  const double f = frame.camera.intrinsics.fx;
  // the angle between the line of sight and the tray normal
  const Eigen::Vector3d normal_C = X_CT.linear().col(2);
  const double cos_view = std::clamp(std::fabs(normal_C.z()), 0.0, 1.0);
  const double sin_view = std::sqrt(1 - cos_view * cos_view);
  const double d = 2 * part.radius;
  const double stand_out = std::max(0.0, part.length - tray.hole_depth);
  // the top ellipse plus the visible side above the tray
  return (f / z) * (f / z) * (M_PI / 4 * d * d * cos_view + d * stand_out * sin_view);
}

std::unique_ptr<Detector> MakeOracleDetector(const OracleDetectorOptions& options,
                                             const GroundTruth& truth, uint64_t seed) {
  yaml::ThrowIfInvalid(options.Validate(), "OracleDetectorOptions");
  return std::make_unique<OracleDetector>(options, truth, seed);
}

}  // namespace traytwin::perception

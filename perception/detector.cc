#include "perception/detector.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "common/errors.h"
#include "common/rng.h"

namespace traytwin::perception {
namespace {

class ClassicalDetector : public Detector {
 public:
  ClassicalDetector(const ClassicalDetectorOptions& options, const PartDims& part,
                    double hole_depth)
      : options_(options), part_(part), stand_out_(std::max(0.0, part.length - hole_depth)) {}
  const char* name() const override { return "classical"; }

  std::vector<Detection> Detect(const Frame& frame, const TrayPrior& tray) const override {
    const cv::Mat region = TrayImageRegion(frame, tray, stand_out_ + part_.radius);
    const cv::Rect roi = cv::boundingRect(region);
    std::vector<Detection> out;
    if (roi.area() == 0) return out;
    cv::Mat grey;
    cv::cvtColor(frame.rgb(roi), grey, cv::COLOR_RGB2GRAY);
    cv::Mat dark = grey < options_.dark_threshold * 255;
    dark &= region(roi);
    if (options_.open_radius_px > 0) {
      const int k = 2 * options_.open_radius_px + 1;
      cv::morphologyEx(dark, dark, cv::MORPH_OPEN,
                       cv::getStructuringElement(cv::MORPH_ELLIPSE, {k, k}));
    }
    cv::Mat labels, stats, centroids;
    const int n = cv::connectedComponentsWithStats(dark, labels, stats, centroids, 8, CV_32S);
    const double expected = ExpectedPartArea(frame, tray, part_);
    const std::vector<AxisImage> axes = ProjectAxes(frame, tray, roi);
    for (int i = 1; i < n; ++i) {
      const int area = stats.at<int>(i, cv::CC_STAT_AREA);
      if (area < options_.min_area_ratio * expected) continue;
      const cv::Rect box(stats.at<int>(i, cv::CC_STAT_LEFT), stats.at<int>(i, cv::CC_STAT_TOP),
                         stats.at<int>(i, cv::CC_STAT_WIDTH), stats.at<int>(i, cv::CC_STAT_HEIGHT));
      // the size bound holds for each piece: a column of touching parts (a whole tray row seen
      // from its end) is larger than any one part and splits into parts each within it
      for (const cv::Mat& piece :
           Split(labels(box) == i, box, axes, options_.min_area_ratio * expected)) {
        if (cv::countNonZero(piece) > options_.max_area_ratio * expected) continue;
        Detection d;
        d.box = cv::boundingRect(piece);
        d.mask = piece(d.box).clone();
        d.box.x += box.x;
        d.box.y += box.y;
        // darker and closer to the expected size scores higher
        const double pixels = cv::countNonZero(d.mask);
        const double mean_grey = cv::mean(grey(d.box), d.mask)[0] / 255.0;
        const double size = std::min(pixels / expected, expected / pixels);
        d.score = std::clamp(size * (1.0 - mean_grey / options_.dark_threshold), 0.0, 1.0);
        d.box.x += roi.x;
        d.box.y += roi.y;
        out.push_back(std::move(d));
      }
    }
    return out;
  }

 private:
  // An upright part's axis in the image, from its hole's centre on the tray's top to the
  // height the part stands out to (pixels of the detector's region of interest).
  struct AxisImage {
    cv::Point2d a, b;
    double Distance2(const cv::Point2d& p) const {
      const cv::Point2d ab = b - a, ap = p - a;
      const double len2 = ab.dot(ab);
      const double t = len2 > 0 ? std::clamp(ap.dot(ab) / len2, 0.0, 1.0) : 0.0;
      const cv::Point2d off = ap - t * ab;
      return off.dot(off);
    }
  };

  std::vector<AxisImage> ProjectAxes(const Frame& frame, const TrayPrior& tray,
                                     const cv::Rect& roi) const {
    const Eigen::Isometry3d X_CW = frame.camera.X_WC.inverse();
    const Eigen::Vector3d up = tray.X_WT.linear().col(2);
    std::vector<AxisImage> axes;
    for (const TrayHole& hole : tray.holes) {
      const Eigen::Vector3d a_C = X_CW * hole.p_W, b_C = X_CW * (hole.p_W + stand_out_ * up);
      if (a_C.z() <= 0 || b_C.z() <= 0) continue;
      const Eigen::Vector2d a = frame.camera.intrinsics.Project(a_C),
                            b = frame.camera.intrinsics.Project(b_C);
      axes.push_back({{a.x() - roi.x, a.y() - roi.y}, {b.x() - roi.x, b.y() - roi.y}});
    }
    return axes;
  }

  // Parts of neighbouring holes that touch in the image (rows running away from an oblique
  // camera close up) make one dark component: each pixel goes to the hole whose upright axis
  // it lies nearest in the image, and the component is split where two or more holes get at
  // least a part's smallest area each; the pixels of the others go to the nearest of those. A
  // component that no two holes share stays whole (a leaning part reaches toward its
  // neighbour's axis with a sliver, never a part's area).
  static std::vector<cv::Mat> Split(const cv::Mat& mask, const cv::Rect& box,
                                    const std::vector<AxisImage>& axes, double min_area) {
    // the holes whose axes come near the component
    const double reach = std::max(box.width, box.height);
    const cv::Point2d centre(box.x + 0.5 * box.width, box.y + 0.5 * box.height);
    std::vector<const AxisImage*> near;
    for (const AxisImage& axis : axes) {
      if (axis.Distance2(centre) <= reach * reach) near.push_back(&axis);
    }
    // each pixel of the mask to the nearest of `among`, by index into it; f(r, c, index)
    auto assign = [&](const std::vector<const AxisImage*>& among, const auto& f) {
      for (int r = 0; r < mask.rows; ++r) {
        for (int c = 0; c < mask.cols; ++c) {
          if (!mask.at<uchar>(r, c)) continue;
          const cv::Point2d p(box.x + c, box.y + r);
          size_t best = 0;
          double best2 = among[0]->Distance2(p);
          for (size_t k = 1; k < among.size(); ++k) {
            const double d2 = among[k]->Distance2(p);
            if (d2 < best2) {
              best = k;
              best2 = d2;
            }
          }
          f(r, c, best);
        }
      }
    };
    std::vector<const AxisImage*> kept;
    if (near.size() >= 2) {
      std::vector<int> count(near.size(), 0);
      assign(near, [&](int, int, size_t k) { ++count[k]; });
      for (size_t k = 0; k < near.size(); ++k) {
        if (count[k] >= min_area) kept.push_back(near[k]);
      }
    }
    if (kept.size() < 2) return {mask.clone()};
    std::vector<cv::Mat> pieces;
    for (size_t k = 0; k < kept.size(); ++k)
      pieces.emplace_back(mask.size(), CV_8UC1, cv::Scalar(0));
    assign(kept, [&](int r, int c, size_t k) { pieces[k].at<uchar>(r, c) = 255; });
    return pieces;
  }

  ClassicalDetectorOptions options_;
  PartDims part_;
  double stand_out_;
};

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

std::unique_ptr<Detector> MakeClassicalDetector(const ClassicalDetectorOptions& options,
                                                const PartDims& part, double hole_depth) {
  yaml::ThrowIfInvalid(options.Validate(), "ClassicalDetectorOptions");
  return std::make_unique<ClassicalDetector>(options, part, hole_depth);
}

std::unique_ptr<Detector> MakeOracleDetector(const OracleDetectorOptions& options,
                                             const GroundTruth& truth, uint64_t seed) {
  yaml::ThrowIfInvalid(options.Validate(), "OracleDetectorOptions");
  return std::make_unique<OracleDetector>(options, truth, seed);
}

}  // namespace traytwin::perception

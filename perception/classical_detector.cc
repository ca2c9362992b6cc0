// The classical detector: parts told from the tray by how their grey level differs from the
// tray's and by how far they stand out of the tray's top plane, with every level taken from the
// frame itself, so a bright part on a dark tray, a coloured part or a real capture's lighting
// needs no setting. What it measures in each frame:
//  - the tray's look: the grey level and height of the tray's top face at the corners of the
//    hole cells (between the holes, where no part stands), their medians and robust spreads;
//  - the part's look: of the pixels where an upright part may appear (each hole's axis drawn
//    as wide as the part), those that stand out of the tray by more than the height noise
//    allows and differ from the tray's grey by more than its noise (without enough of them,
//    those without depth too); their summed difference gives the polarity, their median (else
//    their 95th percentile) difference the contrast.
// A pixel of the tray's image region is a part's where it differs from the tray's grey toward
// the part's by three quarters of the contrast, or by more than the grey noise and stands out of
// the tray; for a part brighter than the tray, also where it is brighter than the noise allows
// and joins such pixels. Blobs are sized against the image area a part has at the depth of the
// hole they are nearest to, and those whose samples lie mostly down in a hole are dropped. The
// README's "The classical detector" gives each rule's reason.

#include <algorithm>
#include <cmath>
#include <functional>
#include <opencv2/imgproc.hpp>
#include <set>

#include "common/lean.h"
#include "perception/cell_thresholds.h"
#include "perception/detector.h"

namespace traytwin::perception {
namespace {

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

// A Gaussian's standard deviation from the median absolute deviation of its samples.
double RobustSigma(const std::vector<double>& v, double median) {
  std::vector<double> dev;
  dev.reserve(v.size());
  for (double x : v) dev.push_back(std::abs(x - median));
  return 1.4826 * Median(std::move(dev));
}

// Heights above the tray's top plane of the points a depth image shows: for pixel (u, v) at
// planar depth z the point is z ((u - cx) / fx, (v - cy) / fy, 1), its height n . p - n . o.
class HeightMap {
 public:
  HeightMap(const Frame& frame, const Eigen::Isometry3d& X_CT) : frame_(frame) {
    const CameraIntrinsics& k = frame.camera.intrinsics;
    usable_ = frame.depth.type() == CV_16UC1 && frame.depth.cols == k.width &&
              frame.depth.rows == k.height;
    const Eigen::Vector3d n = X_CT.linear().col(2);
    offset_ = n.dot(X_CT.translation());
    along_u_.resize(k.width);
    along_v_.resize(k.height);
    for (int u = 0; u < k.width; ++u) along_u_[u] = n.x() * (u - k.cx) / k.fx;
    for (int v = 0; v < k.height; ++v) along_v_[v] = n.y() * (v - k.cy) / k.fy + n.z();
  }
  bool has_depth() const { return usable_; }
  // false where the frame has no depth at (u, v)
  bool At(int u, int v, double* h) const {
    if (!has_depth()) return false;
    const uint16_t raw = frame_.depth.at<uint16_t>(v, u);
    if (raw == 0) return false;
    *h = raw * frame_.camera.depth_scale * (along_u_[u] + along_v_[v]) - offset_;
    return true;
  }

 private:
  const Frame& frame_;
  bool usable_ = false;  // a depth image of the camera's size
  double offset_ = 0;
  std::vector<double> along_u_, along_v_;
};

// The tray's top face as the frame shows it between the holes.
struct TrayLook {
  int samples = 0;
  double grey = 0, grey_sigma = 0;  // 0-255
  int height_samples = 0;
  double height = 0, height_sigma = 0;  // metres above the tray plane as given
};

TrayLook LookAtTray(const Frame& frame, const TrayPrior& tray, const cv::Mat& grey_image,
                    const cv::Rect& read, const HeightMap& heights) {
  const Eigen::Isometry3d X_CT = frame.camera.X_WC.inverse() * tray.X_WT;
  const Eigen::Isometry3d X_TW = tray.X_WT.inverse();
  const CameraIntrinsics& k = frame.camera.intrinsics;
  // the cells' corners, each once (keyed in half pitches)
  std::set<std::pair<long, long>> corners;
  const double half = 0.5 * tray.pitch;
  for (const TrayHole& hole : tray.holes) {
    const Eigen::Vector3d p_T = X_TW * hole.p_W;
    for (double sx : {-1.0, 1.0})
      for (double sy : {-1.0, 1.0})
        corners.emplace(std::lround((p_T.x() + sx * half) / half),
                        std::lround((p_T.y() + sy * half) / half));
  }
  std::vector<double> greys, hs;
  for (const auto& [ix, iy] : corners) {
    const Eigen::Vector3d p_C = X_CT * Eigen::Vector3d(ix * half, iy * half, 0.0);
    if (p_C.z() <= 0) continue;
    const Eigen::Vector2d px = k.Project(p_C);
    const int u0 = static_cast<int>(std::lround(px.x())),
              v0 = static_cast<int>(std::lround(px.y()));
    // a 3 x 3 patch, whole within the grey levels read
    if (u0 - 1 < read.x || v0 - 1 < read.y || u0 + 1 >= read.x + read.width ||
        v0 + 1 >= read.y + read.height)
      continue;
    for (int v = v0 - 1; v <= v0 + 1; ++v) {
      for (int u = u0 - 1; u <= u0 + 1; ++u) {
        greys.push_back(grey_image.at<uchar>(v, u));
        double h = 0;
        if (heights.At(u, v, &h)) hs.push_back(h);
      }
    }
  }
  TrayLook look;
  look.samples = static_cast<int>(greys.size());
  look.grey = Median(greys);
  // an 8-bit level is uniform within its step: at least 1/sqrt(12) of one
  look.grey_sigma = std::max(RobustSigma(greys, look.grey), 1 / std::sqrt(12.0));
  look.height_samples = static_cast<int>(hs.size());
  look.height = Median(hs);
  look.height_sigma =
      std::max(RobustSigma(hs, look.height), frame.camera.depth_scale / std::sqrt(12.0));
  return look;
}

// Where a pixel's depth puts it relative to the tray's top face.
enum HeightClass { kNoDepth, kAbove, kLevel, kBelow };

class ClassicalDetector : public Detector {
 public:
  ClassicalDetector(const ClassicalDetectorOptions& options, const PartDims& part,
                    double hole_depth)
      : options_(options),
        part_(part),
        hole_depth_(hole_depth),
        stand_out_(std::max(0.0, part.length - hole_depth)) {}
  const char* name() const override { return "classical"; }

  std::vector<Detection> Detect(const Frame& frame, const TrayPrior& tray) const override {
    const cv::Mat region = TrayImageRegion(frame, tray, stand_out_ + part_.radius);
    const cv::Rect roi = cv::boundingRect(region);
    std::vector<Detection> out;
    const CameraIntrinsics& k = frame.camera.intrinsics;
    if (roi.area() == 0 || frame.rgb.type() != CV_8UC3 || frame.rgb.cols != k.width ||
        frame.rgb.rows != k.height)
      return out;
    // grey levels where they are read: the region and the tray samples' patches just beyond it
    const cv::Rect image(0, 0, frame.rgb.cols, frame.rgb.rows);
    const cv::Rect read = cv::Rect(roi.x - 2, roi.y - 2, roi.width + 4, roi.height + 4) & image;
    cv::Mat grey(frame.rgb.size(), CV_8UC1);
    cv::Mat grey_read = grey(read);
    cv::cvtColor(frame.rgb(read), grey_read, cv::COLOR_RGB2GRAY);
    const Eigen::Isometry3d X_CT = frame.camera.X_WC.inverse() * tray.X_WT;
    const HeightMap heights(frame, X_CT);
    const TrayLook look = LookAtTray(frame, tray, grey, read, heights);
    if (look.samples == 0) return out;  // no cell corner of the tray in the image
    const std::vector<HoleView> holes = ViewHoles(frame, tray, roi);
    if (holes.empty()) return out;

    // a sample higher than the tray's height noise allows stands out of it: heights tell parts
    // (the part of them that reaches above that) from the tray while that is below the stand-out
    const double tau_h = kNoiseSigmas * look.height_sigma;
    const bool use_height = look.height_samples > 0 && tau_h < stand_out_;
    const double top = part_.length + tau_h;  // nothing of a part is higher (the arm may be)
    // a hole's floor lies below what the height noise allows for the tray's top
    const bool use_below = look.height_samples > 0 && tau_h < hole_depth_;
    const auto height = [&](int u, int v) {
      double h = 0;
      if (!heights.At(u, v, &h)) return kNoDepth;
      h -= look.height;
      return h > tau_h && h < top ? kAbove : h < -tau_h ? kBelow : kLevel;
    };

    const PartLook part = LookAtParts(grey, region, holes, look, use_height, height);
    const double grey_noise = kNoiseSigmas * look.grey_sigma;
    cv::Mat found(roi.size(), CV_8UC1, cv::Scalar(0));
    for (int r = 0; r < roi.height; ++r) {
      const uchar* in_region = region.ptr<uchar>(r + roi.y) + roi.x;
      const uchar* g = grey.ptr<uchar>(r + roi.y) + roi.x;
      uchar* f = found.ptr<uchar>(r);
      for (int c = 0; c < roi.width; ++c) {
        if (!in_region[c]) continue;
        const double e = part.usable ? part.polarity * (g[c] - look.grey) : 0.0;
        if (e > 0.75 * part.contrast) {
          f[c] = 255;  // the part's own look, whatever the depth (which may blend it away)
        } else if (use_height && (!part.usable || e > grey_noise)) {
          f[c] = height(c + roi.x, r + roi.y) == kAbove ? 255 : 0;
        }
        if (f[c] == 0 && part.polarity > 0 && e > grey_noise &&
            !(use_below && height(c + roi.x, r + roi.y) == kBelow)) {
          // brighter than the tray's top: nothing else on the tray is, since a hole or a
          // shadow gets less light than the open top face; kept where it joins a part's pixels
          f[c] = kWeak;
        }
      }
    }
    if (part.polarity > 0) KeepJoined(&found);
    if (options_.open_radius_px > 0) {
      const int k = 2 * options_.open_radius_px + 1;
      cv::morphologyEx(found, found, cv::MORPH_OPEN,
                       cv::getStructuringElement(cv::MORPH_ELLIPSE, {k, k}));
    }
    cv::Mat labels, stats, centroids;
    const int n = cv::connectedComponentsWithStats(found, labels, stats, centroids, 8, CV_32S);
    for (int i = 1; i < n; ++i) {
      const cv::Point2d centre(centroids.at<double>(i, 0), centroids.at<double>(i, 1));
      const double expected = Nearest(holes, centre).expected_area;
      const int area = stats.at<int>(i, cv::CC_STAT_AREA);
      if (area < options_.min_area_ratio * expected) continue;
      const cv::Rect box(stats.at<int>(i, cv::CC_STAT_LEFT), stats.at<int>(i, cv::CC_STAT_TOP),
                         stats.at<int>(i, cv::CC_STAT_WIDTH), stats.at<int>(i, cv::CC_STAT_HEIGHT));
      // the size bound holds for each piece: a column of touching parts (a whole tray row seen
      // from its end) is larger than any one part and splits into parts each within it
      for (const cv::Mat& piece : Split(labels(box) == i, box, holes, options_.min_area_ratio)) {
        Detection d;
        d.box = cv::boundingRect(piece);
        d.mask = piece(d.box).clone();
        d.box.x += box.x;
        d.box.y += box.y;
        const cv::Moments mo = cv::moments(d.mask, true);
        if (mo.m00 <= 0) continue;
        const double pixels = mo.m00;
        const cv::Point2d middle(d.box.x + mo.m10 / mo.m00, d.box.y + mo.m01 / mo.m00);
        const HoleView& hole = Nearest(holes, middle);
        const double own = hole.expected_area;
        if (pixels > options_.max_area_ratio * own) continue;
        // no part in a hole has its middle farther from the hole's axis than the hole's rim
        // and its full length leant over
        if (hole.Distance2(middle) > hole.reach_px * hole.reach_px) continue;
        // a cylinder seen from anywhere is its diameter across in every direction: half of it
        // at least, a neighbour hiding the rest
        if (std::min(d.box.width, d.box.height) < hole.radius_px) continue;
        // a shadowed hole's wall may look as dark as a part, but its depth lies down in the
        // hole: most of a part's samples do not (a few may, blended with the hole behind it)
        if (use_below && MostlyBelow(d.mask, {d.box.x + roi.x, d.box.y + roi.y}, height)) continue;
        // closer to the expected size, and to the part's grey level, scores higher
        const double size = std::min(pixels / own, own / pixels);
        double likeness = 1.0;
        if (part.usable) {
          const cv::Rect at(d.box.x + roi.x, d.box.y + roi.y, d.box.width, d.box.height);
          const double mean = cv::mean(grey(at), d.mask)[0];
          likeness = std::clamp(part.polarity * (mean - look.grey) / part.contrast, 0.0, 1.0);
        }
        d.score = std::clamp(size * likeness, 0.0, 1.0);
        d.box.x += roi.x;
        d.box.y += roi.y;
        out.push_back(std::move(d));
      }
    }
    return out;
  }

 private:
  // A hole as the image shows it: an upright part's axis, from the hole's centre on the tray's
  // top to the height the part stands out to (pixels of the region of interest), the part's
  // radius there and the image area it covers.
  struct HoleView {
    cv::Point2d a, b;
    double radius_px = 0;
    double reach_px = 0;  // how far from the axis a part's pixels may lie
    double expected_area = 0;
    double Distance2(const cv::Point2d& p) const {
      const cv::Point2d ab = b - a, ap = p - a;
      const double len2 = ab.dot(ab);
      const double t = len2 > 0 ? std::clamp(ap.dot(ab) / len2, 0.0, 1.0) : 0.0;
      const cv::Point2d off = ap - t * ab;
      return off.dot(off);
    }
  };

  static constexpr uchar kWeak = 128;

  // Whether more than half of the samples with depth of `mask` (placed at `origin` in the
  // image) lie below the tray's top.
  template <typename Height>
  static bool MostlyBelow(const cv::Mat& mask, const cv::Point& origin, const Height& height) {
    int with_depth = 0, below = 0;
    for (int r = 0; r < mask.rows; ++r) {
      const uchar* m = mask.ptr<uchar>(r);
      for (int c = 0; c < mask.cols; ++c) {
        if (!m[c]) continue;
        const HeightClass at = height(c + origin.x, r + origin.y);
        with_depth += at != kNoDepth;
        below += at == kBelow;
      }
    }
    return 2 * below > with_depth;
  }

  // Hysteresis: the weak pixels (kWeak) of the connected sets that hold a sure one (255) become
  // sure, the others none.
  static void KeepJoined(cv::Mat* found) {
    cv::Mat labels;
    const int n = cv::connectedComponents(*found > 0, labels, 8, CV_32S);
    std::vector<uchar> sure(n, 0);
    for (int r = 0; r < found->rows; ++r) {
      const uchar* f = found->ptr<uchar>(r);
      const int* l = labels.ptr<int>(r);
      for (int c = 0; c < found->cols; ++c)
        if (f[c] == 255) sure[l[c]] = 1;
    }
    for (int r = 0; r < found->rows; ++r) {
      uchar* f = found->ptr<uchar>(r);
      const int* l = labels.ptr<int>(r);
      for (int c = 0; c < found->cols; ++c)
        if (f[c]) f[c] = sure[l[c]] ? 255 : 0;
    }
  }

  static const HoleView& Nearest(const std::vector<HoleView>& holes, const cv::Point2d& p) {
    return *std::min_element(holes.begin(), holes.end(), [&](const HoleView& x, const HoleView& y) {
      return x.Distance2(p) < y.Distance2(p);
    });
  }

  // Each hole's axis and the area an upright part there covers: at the planar depth z of the
  // middle of its exposed length, seen at the angle between that line of sight and the tray's
  // normal, the top's ellipse plus the side above the tray, (f / z)^2 (pi/4 d^2 cos + d s sin).
  std::vector<HoleView> ViewHoles(const Frame& frame, const TrayPrior& tray,
                                  const cv::Rect& roi) const {
    const Eigen::Isometry3d X_CW = frame.camera.X_WC.inverse();
    const Eigen::Vector3d up = tray.X_WT.linear().col(2), up_C = X_CW.linear() * up;
    const CameraIntrinsics& k = frame.camera.intrinsics;
    const double d = 2 * part_.radius;
    const double max_lean = MaxLean(0.5 * tray.hole_diameter, tray.hole_depth, part_.radius);
    std::vector<HoleView> holes;
    for (const TrayHole& hole : tray.holes) {
      const Eigen::Vector3d a_C = X_CW * hole.p_W, b_C = X_CW * (hole.p_W + stand_out_ * up);
      const Eigen::Vector3d mid_C = 0.5 * (a_C + b_C);
      if (a_C.z() <= 0 || b_C.z() <= 0) continue;
      const Eigen::Vector2d a = k.Project(a_C), b = k.Project(b_C);
      const double cos_view = std::clamp(std::abs(mid_C.normalized().dot(up_C)), 0.0, 1.0);
      const double sin_view = std::sqrt(1 - cos_view * cos_view);
      const double scale = k.fx / mid_C.z();
      HoleView h;
      h.a = {a.x() - roi.x, a.y() - roi.y};
      h.b = {b.x() - roi.x, b.y() - roi.y};
      h.radius_px = scale * part_.radius;
      h.reach_px = scale * (0.5 * tray.hole_diameter + part_.length * std::sin(max_lean)) + 1;
      h.expected_area = scale * scale * (M_PI / 4 * d * d * cos_view + d * stand_out_ * sin_view);
      holes.push_back(h);
    }
    return holes;
  }

  // The part's grey level, from the pixels where upright parts may appear (each hole's axis
  // drawn as wide as the part) that differ from the tray's grey by more than its noise: those
  // that stand out of the tray, where there are enough of them (a part's smallest area), as
  // they are a part's; else those without depth as well, among which the hole interiors of a
  // mostly empty tray may be the most, and of which the part's are the most different from the
  // tray (a part whose look lies between the tray's and a shadowed hole's stands out of it).
  struct PartLook {
    bool usable = false;  // the part differs from the tray in grey enough to be told by it
    int polarity = 0;     // -1: darker than the tray, +1: brighter
    double contrast = 0;  // |part's level - tray's|, 0-255
  };

  template <typename Height>
  PartLook LookAtParts(const cv::Mat& grey, const cv::Mat& region,
                       const std::vector<HoleView>& holes, const TrayLook& look, bool use_height,
                       const Height& height) const {
    const cv::Rect roi = cv::boundingRect(region);
    cv::Mat where(roi.size(), CV_8UC1, cv::Scalar(0));
    for (const HoleView& h : holes) {
      const int width = std::max(1, static_cast<int>(std::lround(2 * h.radius_px)));
      cv::line(where, h.a, h.b, cv::Scalar(255), width);
    }
    const double noise = kNoiseSigmas * look.grey_sigma;
    std::vector<double> above, unknown;  // grey minus the tray's
    for (int r = 0; r < roi.height; ++r) {
      const uchar* w = where.ptr<uchar>(r);
      const uchar* in_region = region.ptr<uchar>(r + roi.y) + roi.x;
      const uchar* g = grey.ptr<uchar>(r + roi.y) + roi.x;
      for (int c = 0; c < roi.width; ++c) {
        if (!w[c] || !in_region[c]) continue;
        const double diff = g[c] - look.grey;
        if (std::abs(diff) <= noise) continue;
        const HeightClass at = use_height ? height(c + roi.x, r + roi.y) : kNoDepth;
        if (at == kAbove) above.push_back(diff);
        if (at == kNoDepth) unknown.push_back(diff);
      }
    }
    double smallest = INFINITY;
    for (const HoleView& h : holes) smallest = std::min(smallest, h.expected_area);
    const double enough = std::max(1.0, options_.min_area_ratio * smallest);
    const bool by_height = static_cast<double>(above.size()) >= enough;
    std::vector<double> pool = above;
    if (!by_height) pool.insert(pool.end(), unknown.begin(), unknown.end());
    PartLook part;
    double sum = 0;
    for (double d : pool) sum += d;
    part.polarity = options_.polarity == Polarity::kDark     ? -1
                    : options_.polarity == Polarity::kBright ? 1
                    : sum < 0                                ? -1
                                                             : 1;
    std::vector<double> side;  // differences toward the part's side, positive
    for (double d : pool)
      if (d * part.polarity > 0) side.push_back(d * part.polarity);
    if (static_cast<double>(side.size()) < enough) return part;
    if (by_height) {
      part.contrast = Median(std::move(side));
    } else {
      // the twentieth most different
      const auto at = side.begin() + static_cast<std::ptrdiff_t>(side.size() / 20);
      std::nth_element(side.begin(), at, side.end(), std::greater<double>());
      part.contrast = *at;
    }
    // the contrast must put its thresholds clear of the tray's grey noise
    part.usable = 0.5 * part.contrast > noise;
    return part;
  }

  // Parts of neighbouring holes that touch in the image (rows running away from an oblique
  // camera close up) make one component: each pixel goes to the hole whose upright axis it lies
  // nearest in the image, and the component is split where two or more holes get at least
  // `min_ratio` of their part's area each; the pixels of the others go to the nearest of those.
  // A component that no two holes share stays whole (a leaning part reaches toward its
  // neighbour's axis with a sliver, never a part's area).
  static std::vector<cv::Mat> Split(const cv::Mat& mask, const cv::Rect& box,
                                    const std::vector<HoleView>& holes, double min_ratio) {
    // the holes whose axes come near the component
    const double reach = std::max(box.width, box.height);
    const cv::Point2d centre(box.x + 0.5 * box.width, box.y + 0.5 * box.height);
    std::vector<const HoleView*> near;
    for (const HoleView& h : holes) {
      if (h.Distance2(centre) <= reach * reach) near.push_back(&h);
    }
    // each pixel of the mask to the nearest of `among`, by index into it; f(r, c, index)
    auto assign = [&](const std::vector<const HoleView*>& among, const auto& f) {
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
    std::vector<const HoleView*> kept;
    if (near.size() >= 2) {
      std::vector<int> count(near.size(), 0);
      assign(near, [&](int, int, size_t k) { ++count[k]; });
      for (size_t k = 0; k < near.size(); ++k) {
        if (count[k] >= min_ratio * near[k]->expected_area) kept.push_back(near[k]);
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
  double hole_depth_;
  double stand_out_;
};

}  // namespace

std::unique_ptr<Detector> MakeClassicalDetector(const ClassicalDetectorOptions& options,
                                                const PartDims& part, double hole_depth) {
  yaml::ThrowIfInvalid(options.Validate(), "ClassicalDetectorOptions");
  return std::make_unique<ClassicalDetector>(options, part, hole_depth);
}

}  // namespace traytwin::perception

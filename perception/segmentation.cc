#include "perception/segmentation.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace traytwin::perception {

double TopLimit(const TrayPrior& tray, const PartDims& part, double max_lean) {
  return std::max(0.0, part.length - tray.hole_depth) + 2 * part.radius * std::sin(max_lean);
}

namespace {

// Image rectangle of the tray-frame box [lo, hi].
cv::Rect Footprint(const Frame& frame, const Eigen::Isometry3d& X_CT, const Eigen::Vector3d& lo,
                   const Eigen::Vector3d& hi) {
  const CameraIntrinsics& k = frame.camera.intrinsics;
  double u0 = 1e9, v0 = 1e9, u1 = -1e9, v1 = -1e9;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d p_T(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(),
                              i & 4 ? hi.z() : lo.z());
    const Eigen::Vector3d p_C = X_CT * p_T;
    if (p_C.z() <= 1e-6) return {};
    const Eigen::Vector2d px = k.Project(p_C);
    u0 = std::min(u0, px.x());
    v0 = std::min(v0, px.y());
    u1 = std::max(u1, px.x());
    v1 = std::max(v1, px.y());
  }
  // clamped to the image in double before any conversion to int, so no projection overflows
  const double x0 = std::clamp(std::floor(u0), 0.0, double(k.width));
  const double y0 = std::clamp(std::floor(v0), 0.0, double(k.height));
  const double x1 = std::clamp(std::ceil(u1) + 1, 0.0, double(k.width));
  const double y1 = std::clamp(std::ceil(v1) + 1, 0.0, double(k.height));
  if (!(x1 > x0 && y1 > y0)) return {};  // outside the image, or not a number
  return cv::Rect(static_cast<int>(x0), static_cast<int>(y0), static_cast<int>(x1 - x0),
                  static_cast<int>(y1 - y0));
}

struct VirtualBox {
  Eigen::Vector3d lo, hi;  // in T
  cv::Rect footprint;
};

VirtualBox VirtualBoxOf(const Frame& frame, const TrayPrior& tray, int h, const PartDims& part,
                        const SegmentationOptions& options, double max_lean) {
  const Eigen::Vector3d c = tray.X_WT.inverse() * tray.holes[h].p_W;
  const double half = 0.5 * options.virtual_box_size;
  VirtualBox box;
  box.lo = Eigen::Vector3d(c.x() - half, c.y() - half, -tray.hole_depth);
  box.hi = Eigen::Vector3d(c.x() + half, c.y() + half,
                           TopLimit(tray, part, max_lean) + options.virtual_box_margin);
  box.footprint = Footprint(frame, frame.camera.X_WC.inverse() * tray.X_WT, box.lo, box.hi);
  return box;
}

bool Inside(const Eigen::Vector3d& p, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  return (p.array() >= lo.array()).all() && (p.array() <= hi.array()).all();
}

}  // namespace

TrayPointImage::TrayPointImage(const Frame& frame, const Eigen::Isometry3d& X_WT, cv::Rect roi)
    : roi_(roi & cv::Rect(0, 0, frame.depth.cols, frame.depth.rows)) {
  points_.create(roi_.height, roi_.width, CV_32FC3);
  valid_.create(roi_.height, roi_.width, CV_8UC1);
  const Eigen::Isometry3d X_TC = X_WT.inverse() * frame.camera.X_WC;
  const CameraIntrinsics& k = frame.camera.intrinsics;
  for (int r = 0; r < roi_.height; ++r) {
    const uint16_t* d = frame.depth.ptr<uint16_t>(roi_.y + r);
    cv::Vec3f* p = points_.ptr<cv::Vec3f>(r);
    uint8_t* ok = valid_.ptr<uint8_t>(r);
    for (int c = 0; c < roi_.width; ++c) {
      const int u = roi_.x + c;
      ok[c] = d[u] != 0;
      if (!ok[c]) continue;
      const Eigen::Vector3d q =
          X_TC * k.BackProject(u, roi_.y + r, d[u] * frame.camera.depth_scale);
      p[c] = cv::Vec3f(q.x(), q.y(), q.z());
    }
  }
}

bool TrayPointImage::Valid(int u, int v) const {
  if (!roi_.contains({u, v})) return false;
  return valid_.at<uint8_t>(v - roi_.y, u - roi_.x) != 0;
}

Eigen::Vector3d TrayPointImage::At(int u, int v) const {
  const cv::Vec3f& p = points_.at<cv::Vec3f>(v - roi_.y, u - roi_.x);
  return {p[0], p[1], p[2]};
}

cv::Rect VirtualBoxesFootprint(const Frame& frame, const TrayPrior& tray, const PartDims& part,
                               const SegmentationOptions& options, double max_lean) {
  cv::Rect all;
  for (size_t h = 0; h < tray.holes.size(); ++h) {
    const cv::Rect f =
        VirtualBoxOf(frame, tray, static_cast<int>(h), part, options, max_lean).footprint;
    all = all.area() ? (all | f) : f;
  }
  return all;
}

std::vector<int> AssociateDetections(const std::vector<Detection>& detections,
                                     const TrayPointImage& points, const Frame& frame,
                                     const TrayPrior& tray, double lift, double clearance) {
  const Eigen::Isometry3d X_TW = tray.X_WT.inverse();
  std::vector<int> hole(detections.size(), -1);
  for (size_t i = 0; i < detections.size(); ++i) {
    const Detection& d = detections[i];
    // the detection's highest points (a part stands out of the tray) locate it
    std::vector<Eigen::Vector3d> pts;
    for (int v = d.box.y; v < d.box.y + d.box.height; ++v) {
      for (int u = d.box.x; u < d.box.x + d.box.width; ++u) {
        if (!points.Valid(u, v)) continue;
        if (!d.mask.empty() && !d.mask.at<uint8_t>(v - d.box.y, u - d.box.x)) continue;
        const Eigen::Vector3d p = points.At(u, v);
        if (p.z() > clearance) pts.push_back(p);
      }
    }
    if (pts.empty()) {
      // no depth: the hole whose centre, lifted to the part's mid height, projects nearest
      const CameraIntrinsics& k = frame.camera.intrinsics;
      const Eigen::Isometry3d X_CW = frame.camera.X_WC.inverse();
      const Eigen::Vector3d up = tray.X_WT.linear().col(2);
      const cv::Point2d centre(d.box.x + 0.5 * d.box.width, d.box.y + 0.5 * d.box.height);
      double best_px = INFINITY;
      for (size_t h = 0; h < tray.holes.size(); ++h) {
        const Eigen::Vector3d p_C = X_CW * (tray.holes[h].p_W + 0.5 * lift * up);
        if (p_C.z() <= 0) continue;
        const Eigen::Vector2d px = k.Project(p_C);
        // within half a pitch, in pixels at that depth
        const double dist = std::hypot(px.x() - centre.x, px.y() - centre.y);
        if (dist < best_px && dist < 0.5 * tray.pitch * k.fx / p_C.z()) {
          best_px = dist;
          hole[i] = static_cast<int>(h);
        }
      }
      continue;
    }
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& p : pts) mean += p;
    mean /= static_cast<double>(pts.size());
    double best = 0.5 * tray.pitch;
    for (size_t h = 0; h < tray.holes.size(); ++h) {
      const Eigen::Vector3d c = X_TW * tray.holes[h].p_W;
      const double dist = std::hypot(mean.x() - c.x(), mean.y() - c.y());
      if (dist < best) {
        best = dist;
        hole[i] = static_cast<int>(h);
      }
    }
  }
  return hole;
}

std::vector<int> DetectionsOf(int h, const std::vector<int>& detection_hole) {
  std::vector<int> mine;
  for (size_t i = 0; i < detection_hole.size(); ++i) {
    if (detection_hole[i] == h) mine.push_back(static_cast<int>(i));
  }
  return mine;
}

bool CropsByMask(const std::vector<int>& mine, const std::vector<Detection>& detections,
                 const SegmentationOptions& options) {
  return options.crop == CropKind::kMask && !mine.empty() &&
         std::all_of(mine.begin(), mine.end(), [&](int i) { return !detections[i].mask.empty(); });
}

namespace {

// Region growing over the pixels `in` marks 1 within `area`, from the one nearest the hole's
// axis through `centre` (tray frame): a neighbour within `radius` pixels joins when its point
// lies within `grow_distance` of the one it is reached from. The segment's pixels are marked 2
// and their points (world frame) added to `seg`.
void GrowFromNearestToAxis(const TrayPointImage& points, const cv::Rect& area,
                           const Eigen::Vector3d& centre, int radius, double grow_distance,
                           const Eigen::Isometry3d& X_WT, cv::Mat* in, HoleSegment* seg) {
  int seed_u = -1, seed_v = -1;
  double best = std::numeric_limits<double>::infinity();
  for (int v = area.y; v < area.y + area.height; ++v) {
    for (int u = area.x; u < area.x + area.width; ++u) {
      if (!in->at<uint8_t>(v - area.y, u - area.x)) continue;
      const Eigen::Vector3d p = points.At(u, v);
      const double dist = std::hypot(p.x() - centre.x(), p.y() - centre.y());
      if (dist < best) {
        best = dist;
        seed_u = u;
        seed_v = v;
      }
    }
  }
  if (seed_u < 0) return;
  seg->seed_offset = best;
  const double grow2 = grow_distance * grow_distance;
  std::vector<cv::Point> stack = {{seed_u, seed_v}};
  in->at<uint8_t>(seed_v - area.y, seed_u - area.x) = 2;  // 2: in the segment
  while (!stack.empty()) {
    const cv::Point q = stack.back();
    stack.pop_back();
    const Eigen::Vector3d pq = points.At(q.x, q.y);
    seg->points_W.push_back(X_WT * pq);
    for (int dv = -radius; dv <= radius; ++dv) {
      for (int du = -radius; du <= radius; ++du) {
        const int u = q.x + du, v = q.y + dv;
        if (!area.contains({u, v})) continue;
        uint8_t& flag = in->at<uint8_t>(v - area.y, u - area.x);
        if (flag != 1) continue;
        if ((points.At(u, v) - pq).squaredNorm() > grow2) continue;
        flag = 2;
        stack.push_back({u, v});
      }
    }
  }
}

}  // namespace

HoleSegment SegmentHole(int h, const Frame& frame, const TrayPrior& tray, const PartDims& part,
                        double max_lean, const TrayPointImage& points,
                        const std::vector<Detection>& detections,
                        const std::vector<int>& detection_hole, const SegmentationOptions& options,
                        const HoleThresholds& thresholds) {
  HoleSegment seg;
  seg.hole = tray.holes[h].hole;
  const Eigen::Vector3d centre = tray.X_WT.inverse() * tray.holes[h].p_W;
  const VirtualBox vbox = VirtualBoxOf(frame, tray, h, part, options, max_lean);
  const double top = TopLimit(tray, part, max_lean) + options.virtual_box_margin;

  // the crop: pixels (and whether each is in) of the virtual box and the detected boxes
  const std::vector<int> mine = DetectionsOf(h, detection_hole);
  seg.detections = mine;
  const bool by_mask = CropsByMask(mine, detections, options);
  cv::Rect area;
  if (by_mask || !options.use_virtual_boxes) {
    for (int i : mine) area = area.area() ? (area | detections[i].box) : detections[i].box;
  } else {
    area = vbox.footprint;
    if (options.use_detected_boxes) {
      for (int i : mine) area |= detections[i].box;
    }
  }
  area &= points.roi();
  if (area.area() == 0) return seg;
  cv::Mat in(area.size(), CV_8UC1, cv::Scalar(0));
  for (int v = area.y; v < area.y + area.height; ++v) {
    for (int u = area.x; u < area.x + area.width; ++u) {
      if (!points.Valid(u, v)) continue;
      const Eigen::Vector3d p = points.At(u, v);
      if (p.z() < thresholds.surface_clearance || p.z() > top) continue;  // the tray, or too high
      bool keep = false;
      if (by_mask) {
        for (int i : mine) {
          const Detection& d = detections[i];
          keep = keep || (d.box.contains({u, v}) && d.mask.at<uint8_t>(v - d.box.y, u - d.box.x));
        }
      } else {
        keep = options.use_virtual_boxes && Inside(p, vbox.lo, vbox.hi);
        if (options.use_detected_boxes) {
          for (int i : mine) keep = keep || detections[i].box.contains({u, v});
        }
      }
      in.at<uint8_t>(v - area.y, u - area.x) = keep;
    }
  }

  GrowFromNearestToAxis(points, area, centre, options.grow_radius_px, thresholds.grow_distance,
                        tray.X_WT, &in, &seg);
  return seg;
}

}  // namespace traytwin::perception

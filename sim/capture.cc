#include "sim/capture.h"

#include <array>
#include <chrono>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "common/rng.h"
#include "common/timing.h"
#include "common/units.h"
#include "sim/depth_sensor.h"
#include "sim/layout.h"
#include "sim/mjcf_builder.h"
#include "sim/stereo_depth.h"

namespace traytwin::sim {
namespace {

/// Box [x0, y0, x1, y1] (inclusive; x1 = -1 when absent) of each instance 1..n in an image of
/// instance ids, and, when `pixels` is given, how many pixels each covers.
std::vector<std::array<int, 4>> InstanceBoxes(const cv::Mat& ids, int n, std::vector<int>* pixels) {
  std::vector<std::array<int, 4>> box(n + 1, {INT32_MAX, INT32_MAX, -1, -1});
  for (int v = 0; v < ids.rows; ++v) {
    const uint16_t* row = ids.ptr<uint16_t>(v);
    for (int u = 0; u < ids.cols; ++u) {
      const int id = row[u];
      if (id == 0 || id > n) continue;
      if (pixels) ++(*pixels)[id];
      auto& b = box[id];
      b = {std::min(b[0], u), std::min(b[1], v), std::max(b[2], u), std::max(b[3], v)};
    }
  }
  return box;
}

}  // namespace

void ApplyCalibrationError(const Scene& scene, Eigen::Isometry3d* X_WC,
                           perception::TrayPrior* tray) {
  const CalibrationConfig& c = scene.calibration;
  Rng rng(DeriveSeed(static_cast<uint64_t>(scene.seed),
                     static_cast<uint64_t>(RngStream::kCalibration)));
  auto Direction = [&rng] {
    // drawn one by one: the order of a call's arguments is the compiler's choice
    const double x = rng.Normal();
    const double y = rng.Normal();
    const double z = rng.Normal();
    const Eigen::Vector3d u(x, y, z);
    return Eigen::Vector3d(u.norm() > 1e-12 ? u.normalized() : Eigen::Vector3d::UnitX());
  };
  // each pose turned about its own origin and moved, in directions drawn in a fixed order
  auto Error = [&](double distance, double angle, const Eigen::Vector3d& centre) {
    const Eigen::Vector3d move = distance * Direction();
    const Eigen::AngleAxisd turn(angle, Direction());
    Eigen::Isometry3d e = Eigen::Isometry3d::Identity();
    e.translate(centre + move).rotate(turn).translate(-centre);
    return e;
  };
  const Eigen::Isometry3d camera_error =
      Error(c.camera_position_error, c.camera_rotation_error, X_WC->translation());
  const Eigen::Isometry3d tray_error =
      Error(c.tray_position_error, c.tray_rotation_error, tray->X_WT.translation());
  *X_WC = camera_error * *X_WC;
  tray->X_WT = tray_error * tray->X_WT;
  for (perception::TrayHole& h : tray->holes) h.p_W = tray_error * h.p_W;
}

perception::TrayPrior TrayPriorOf(const Scene& scene, const Layout& layout) {
  perception::TrayPrior t;
  t.rows = scene.tray.rows;
  t.cols = scene.tray.cols;
  t.pitch = scene.tray.pitch;
  t.hole_diameter = scene.tray.hole_diameter;
  t.hole_depth = scene.tray.hole_depth;
  t.margin = scene.tray.margin;
  t.thickness = scene.tray.thickness;
  t.X_WT = layout.X_WT;
  for (const HolePlacement& h : layout.holes)
    t.holes.push_back({{h.row, h.col}, h.X_WH.translation()});
  return t;
}

namespace {

// The truth of part k: its hole, mask id and pose, its axis, top and bottom, its tilt, its box
// in the mask with `visible` of its pixels seen (`alone` when no other part hides it), and how
// it settled.
perception::PartTruth PartTruthOf(const Cell& cell, int k, int visible,
                                  const std::array<int, 4>& box, int alone,
                                  const SettleReport* settle) {
  const Layout& layout = cell.layout();
  const PartPlacement& p = layout.parts[k];
  perception::PartTruth t;
  t.hole = {p.row, p.col};
  t.mask_id = k + 1;
  t.X_WP = cell.PartPose(k);
  t.axis_W = t.X_WP.linear().col(2);
  t.top_W = t.X_WP * Eigen::Vector3d(0, 0, 0.5 * layout.part.length);
  t.bottom_W = t.X_WP * Eigen::Vector3d(0, 0, -0.5 * layout.part.length);
  const Eigen::Vector3d hole_axis = layout.holes[p.hole_index].X_WH.linear().col(2);
  t.tilt_deg = std::acos(std::clamp(t.axis_W.dot(hole_axis), -1.0, 1.0)) * 180 / kPi;
  t.requested_tilt_deg = p.requested_tilt * 180 / kPi;
  if (visible > 0) t.bbox = box;
  t.visible_fraction = alone > 0 ? std::min(1.0, double(visible) / alone) : 0.0;
  if (settle) {
    t.settled = settle->parts[k].at_rest;
    t.in_hole = settle->parts[k].in_hole;
  }
  return t;
}

}  // namespace

Capture CaptureFrame(Cell& cell, Renderer& renderer, const SettleReport* settle, bool with_truth,
                     bool with_silhouettes) {
  const Scene& scene = cell.scene();
  const mjModel* m = cell.model();
  mjData* d = cell.data();
  const int camera = RequireId(m, mjOBJ_CAMERA, mjcf_names::kCamera);
  Capture cap;
  perception::Frame& f = cap.frame;
  f.camera.intrinsics = CameraIntrinsicsOf(scene.camera);
  f.camera.depth_scale = scene.camera.depth_unit;
  f.camera.X_WC = CameraPose(scene.camera, cell.layout().X_WT);

  std::vector<uint16_t> geom_instance(m->ngeom, 0);
  for (int k = 0; k < cell.num_parts(); ++k) geom_instance[cell.part_geom(k)] = k + 1;

  auto t0 = std::chrono::steady_clock::now();
  f.rgb = renderer.RenderRgb(d, camera);
  cap.timing.rgb = SecondsSince(t0);
  t0 = std::chrono::steady_clock::now();
  cv::Mat depth;
  renderer.RenderDepthAndInstances(d, camera, geom_instance, &depth, &f.mask);
  cap.timing.depth_mask = SecondsSince(t0);
  t0 = std::chrono::steady_clock::now();
  if (scene.camera.depth_model == DepthModel::kStereo) {
    f.depth = SimulateStereoDepth(m, d, renderer, scene.camera, f.camera.intrinsics.fx,
                                  static_cast<uint64_t>(scene.seed), &cap.stereo);
  } else {
    f.depth = SimulateDepth(depth, f.rgb, scene.camera, f.camera.intrinsics.fx,
                            static_cast<uint64_t>(scene.seed));
  }
  cap.timing.sensor = SecondsSince(t0);
  cap.tray = TrayPriorOf(scene, cell.layout());
  ApplyCalibrationError(scene, &f.camera.X_WC, &cap.tray);
  if (!with_truth) return cap;

  t0 = std::chrono::steady_clock::now();
  const Layout& layout = cell.layout();
  const int n = cell.num_parts();
  // visible pixels and box of each part in the mask
  std::vector<int> visible(n + 1, 0);
  const std::vector<std::array<int, 4>> box = InstanceBoxes(f.mask, n, &visible);
  // neighbours never share a group, so each group renders without mutual occlusion
  std::vector<int> group(n + 1, 0);
  for (int k = 0; k < n; ++k)
    group[k + 1] = 2 * (layout.parts[k].row % 2) + layout.parts[k].col % 2;
  std::vector<cv::Mat> group_ids;
  const std::vector<int> alone = renderer.IsolatedPixelCounts(
      d, camera, geom_instance, group, with_silhouettes ? &group_ids : nullptr);
  if (with_silhouettes) cap.silhouettes.resize(n);
  for (const cv::Mat& ids : group_ids) {
    const std::vector<std::array<int, 4>> whole = InstanceBoxes(ids, n, nullptr);
    for (int k = 0; k < n; ++k) {
      if (whole[k + 1][2] < 0) continue;  // not in this group, or out of view
      Silhouette& s = cap.silhouettes[k];
      s.box = cv::Rect(cv::Point(whole[k + 1][0], whole[k + 1][1]),
                       cv::Point(whole[k + 1][2] + 1, whole[k + 1][3] + 1));
      s.mask = ids(s.box) == k + 1;
    }
  }

  cap.truth.seed = scene.seed;
  cap.truth.X_WC = CameraPose(scene.camera, cell.layout().X_WT);
  cap.truth.X_WT = cell.layout().X_WT;
  cap.truth.has_poses = true;
  for (int k = 0; k < n; ++k) {
    cap.truth.parts.push_back(
        PartTruthOf(cell, k, visible[k + 1], box[k + 1], alone[k + 1], settle));
  }
  cap.timing.truth = SecondsSince(t0);
  return cap;
}

}  // namespace traytwin::sim

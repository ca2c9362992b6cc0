#include "sim/layout.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "common/errors.h"
#include "common/rng.h"

namespace traytwin::sim {
namespace {

constexpr double kTwoPi = 6.283185307179586476925286766559;

// The first `count` entries of a seeded Fisher-Yates shuffle of 0..n-1.
std::vector<int> DrawSubset(int n, int count, uint64_t seed) {
  std::vector<int> items(n);
  std::iota(items.begin(), items.end(), 0);
  Rng rng(seed);
  for (int i = 0; i < count; ++i) {
    const int j = i + static_cast<int>(rng.UniformInt(n - i));
    std::swap(items[i], items[j]);
  }
  items.resize(count);
  std::sort(items.begin(), items.end());
  return items;
}

std::vector<bool> FilledHoles(const Scene& scene) {
  const TrayConfig& tray = scene.tray;
  const int n = tray.rows * tray.cols;
  std::vector<bool> filled(n, false);
  if (!scene.occupancy.filled.empty()) {
    for (const auto& c : scene.occupancy.filled) filled[c[0] * tray.cols + c[1]] = true;
  } else {
    const int count = static_cast<int>(std::lround(scene.occupancy.fill_fraction * n));
    const uint64_t seed = DeriveSeed(scene.seed, static_cast<uint64_t>(RngStream::kOccupancy));
    for (int i : DrawSubset(n, count, seed)) filled[i] = true;
  }
  for (const auto& c : scene.occupancy.empty) filled[c[0] * tray.cols + c[1]] = false;
  return filled;
}

}  // namespace

Eigen::Isometry3d TrayPose(const TrayConfig& tray) {
  Eigen::Isometry3d X_WT = Eigen::Isometry3d::Identity();
  X_WT.linear() = Eigen::AngleAxisd(tray.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  X_WT.translation() = tray.position;
  return X_WT;
}

Eigen::Vector3d HoleCentreInTray(const TrayConfig& tray, int row, int col) {
  return {(col - 0.5 * (tray.cols - 1)) * tray.pitch, (0.5 * (tray.rows - 1) - row) * tray.pitch,
          0.0};
}

Layout BuildLayout(const Scene& scene, const PartDims& part) {
  const TrayConfig& tray = scene.tray;
  Layout layout;
  layout.X_WT = TrayPose(tray);
  layout.hole = {tray.hole_diameter / 2, tray.hole_depth};
  layout.part = part;
  layout.max_tilt = MaxTilt(layout.hole, part);

  for (int r = 0; r < tray.rows; ++r) {
    for (int c = 0; c < tray.cols; ++c) {
      HolePlacement h;
      h.row = r;
      h.col = c;
      h.X_WH = layout.X_WT;
      h.X_WH.translation() = layout.X_WT * HoleCentreInTray(tray, r, c);
      layout.holes.push_back(h);
    }
  }

  const std::vector<bool> filled = FilledHoles(scene);
  std::vector<int> part_holes;
  for (int i = 0; i < static_cast<int>(filled.size()); ++i) {
    if (filled[i]) part_holes.push_back(i);
  }
  const int n_parts = static_cast<int>(part_holes.size());
  const int n_tilted = static_cast<int>(std::lround(scene.tilt.fraction * n_parts));
  std::vector<bool> tilted(n_parts, false);
  const uint64_t tilt_pick_seed = DeriveSeed(scene.seed, static_cast<uint64_t>(RngStream::kTilt));
  for (int i : DrawSubset(n_parts, n_tilted, tilt_pick_seed)) tilted[i] = true;

  for (int k = 0; k < n_parts; ++k) {
    const HolePlacement& hole = layout.holes[part_holes[k]];
    PartPlacement p;
    p.row = hole.row;
    p.col = hole.col;
    p.hole_index = part_holes[k];
    p.mask_id = k + 1;
    p.tilted = tilted[k] && scene.tilt.max > 0;
    // each hole draws from its own stream, so changing one hole leaves the others alone
    Rng rng(DeriveSeed(scene.seed, static_cast<uint64_t>(RngStream::kPartJitter), p.hole_index));
    const double spin = rng.Uniform(0, kTwoPi);
    if (p.tilted) {
      p.requested_tilt = rng.Uniform(scene.tilt.min, scene.tilt.max);
      const double azimuth_in_tray = rng.Uniform(0, kTwoPi);
      p.azimuth = azimuth_in_tray + tray.yaw;
      p.rest =
          TiltedRest(layout.hole, part, std::max(p.requested_tilt, 1e-6), azimuth_in_tray, spin);
    } else {
      const double radius = scene.occupancy.position_jitter * std::sqrt(rng.Uniform());
      const double angle = rng.Uniform(0, kTwoPi);
      const Eigen::Vector2d offset(radius * std::cos(angle), radius * std::sin(angle));
      p.rest = UprightRest(layout.hole, part, offset, spin);
    }
    // parts start a little above their rest so that physics, not placement, seats them
    p.X_WP = hole.X_WH * p.rest.X_HP;
    p.X_WP.translation().z() += kStartLift;
    layout.holes[p.hole_index].has_seat = p.rest.has_seat;
    layout.holes[p.hole_index].seat = p.rest.seat;
    layout.parts.push_back(p);
  }
  return layout;
}

Eigen::Isometry3d CameraPose(const CameraConfig& camera, const Eigen::Isometry3d& X_WT) {
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d h(std::cos(camera.azimuth), std::sin(camera.azimuth), 0.0);
  const Eigen::Vector3d target_T = camera.target;
  const Eigen::Vector3d pos_T =
      target_T + camera.distance * (std::sin(camera.tilt) * h + std::cos(camera.tilt) * z);
  const Eigen::Vector3d z_C = (target_T - pos_T).normalized();
  // image x to the right of the view direction, independent of the tilt (defined at 0 tilt)
  Eigen::Vector3d x_C = z.cross(h);
  x_C = (x_C - x_C.dot(z_C) * z_C).normalized();
  x_C = Eigen::AngleAxisd(camera.roll, z_C) * x_C;
  const Eigen::Vector3d y_C = z_C.cross(x_C);
  Eigen::Isometry3d X_TC = Eigen::Isometry3d::Identity();
  X_TC.linear().col(0) = x_C;
  X_TC.linear().col(1) = y_C;
  X_TC.linear().col(2) = z_C;
  X_TC.translation() = pos_T;
  return X_WT * X_TC;
}

perception::CameraIntrinsics CameraIntrinsicsOf(const CameraConfig& camera) {
  return perception::IntrinsicsFromFovy(camera.width, camera.height, camera.fovy);
}

}  // namespace traytwin::sim

#pragma once
/// Pipeline::HoleModel, which pipeline_fit.cc (the fit by depth) and pipeline_checks.cc (the
/// outline's fits and the checks a pose passes) share.

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <optional>

#include "common/errors.h"
#include "common/lean.h"
#include "common/rng.h"
#include "perception/pipeline.h"
#include "perception/pipeline_internal.h"
#include "perception/segmentation.h"
#include "perception/silhouette.h"
#include "perception/skew.h"
#include "perception/window_blend.h"

namespace traytwin::perception {

// What the fit of one hole's part knows of the cell: the hole prior on its bottom, the
// sensor's noise (and the matcher's window over the part) and ICP's rules. Built in place: the
// sensor points at the blend.
struct Pipeline::HoleModel {
  HoleModel(size_t h, const Frame& frame, const TrayPrior& tray, const CellModel& cell,
            const HoleThresholds& th, const PartDims& part, const ModelIndex& model,
            const PerceptionOptions& options)
      : blend(Around(h, frame, tray, cell, part, model)) {
    const Eigen::Vector3d up = tray.X_WT.linear().col(2);
    // the bottom of the axis lies over the hole's floor, within the play of part in hole
    anchor.p_P = Eigen::Vector3d(0, 0, -0.5 * part.length);
    anchor.up_W = up;
    anchor.target_W = tray.holes[h].p_W - tray.hole_depth * up;
    // half the play across; up and down, the lift of a leaning part's bottom centre
    anchor.sigma = th.prior_sigma;
    anchor.vertical_sigma = th.prior_vertical_sigma;
    // the walls stop the lean: past it, a sample's lateral noise over the hole's depth
    anchor.max_lean = cell.max_lean;
    anchor.lean_sigma = std::max(1e-3, th.sigma_lateral / std::max(tray.hole_depth, 1e-3));
    sensor.camera_W = frame.camera.X_WC.translation();
    sensor.optical_axis_W = frame.camera.X_WC.linear().col(2);
    sensor.fx = frame.camera.intrinsics.fx;
    sensor.noise = cell.noise;
    sensor.lateral_sigma_px = options.icp.lateral_sigma_px;
    sensor.up_W = up;
    sensor.top_height = up.dot(tray.X_WT.translation());
    sensor.clearance = th.surface_clearance;
    // a matcher's window as wide as the part gives its samples one error in common, and draws
    // them toward what surrounds the part
    sensor.shared_sigma = th.sigma_ray * cell.noise.SharedShare(2 * part.radius / th.footprint);
    // samples within one window share their noise and their blend: each counts as many times
    // over as there are samples sharing it (IcpSensor::noise_share, blend_share), so a part no
    // wider than the window weighs like the few independent windows it holds
    auto sharing = [&](double window) {
      return std::clamp(window * window, 1.0, std::max(1.0, th.expected_points));
    };
    sensor.noise_share = sharing(cell.noise.correlation_px);
    if (blend.window() > 1) {
      sensor.blend = &blend;
      sensor.blend_share = sharing(blend.window());
    }
    prior = options.icp.hole_prior ? &anchor : nullptr;
    noise = options.icp.sensor_weights ? &sensor : nullptr;
    rules = RulesOf(options.icp, th);
  }
  HoleModel(const HoleModel&) = delete;
  HoleModel& operator=(const HoleModel&) = delete;

  static BlendScene Around(size_t h, const Frame& frame, const TrayPrior& tray,
                           const CellModel& cell, const PartDims& part, const ModelIndex& model) {
    BlendScene around;
    around.camera = &frame.camera;
    around.X_WT = tray.X_WT;
    around.hole_W = tray.holes[h].p_W;
    around.hole_radius = 0.5 * tray.hole_diameter;
    around.hole_depth = tray.hole_depth;
    around.part = part;
    around.cloud = model.cylinder ? nullptr : &model.model;
    around.baseline = cell.noise.baseline;
    around.window_px = static_cast<int>(std::lround(std::max(1.0, cell.noise.window_px))) | 1;
    return around;
  }

  // Upright over the hole's floor, turned about the axis as X is.
  Eigen::Isometry3d Upright(const Eigen::Isometry3d& X, double length) const {
    const Eigen::Vector3d& up = anchor.up_W;
    Eigen::Vector3d x_axis = X.linear().col(0) - X.linear().col(0).dot(up) * up;
    x_axis = x_axis.norm() > 1e-6 ? x_axis.normalized() : up.unitOrthogonal();
    Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
    out.linear().col(0) = x_axis;
    out.linear().col(1) = up.cross(x_axis);
    out.linear().col(2) = up;
    out.translation() = anchor.target_W + 0.5 * length * up;
    return out;
  }

  WindowBlend blend;
  IcpAnchor anchor;
  IcpSensor sensor;
  const IcpAnchor* prior = nullptr;
  const IcpSensor* noise = nullptr;
  IcpRules rules;
};

}  // namespace traytwin::perception

#include "perception/icp.h"

#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/SVD>

namespace traytwin::perception {
namespace {

struct Pair {
  Eigen::Vector3d q;  // scene point in the model frame
  int m;              // model point
  double w;           // weight of its point-to-plane residual (1 / variance, or 1)
};

struct Context {
  const ModelIndex& model;
  const std::vector<Eigen::Vector3d>& scene_W;
  const IcpOptions& options;
  const IcpAnchor* anchor;
  const IcpSensor* sensor;
};

// Correspondences of the scene (in the model frame) within the distance limit.
void Match(const Context& ctx, const Eigen::Isometry3d& X_WP, std::vector<Pair>* pairs,
           double* sum2) {
  const Eigen::Isometry3d X_PW = X_WP.inverse();
  const double max2 = ctx.options.max_correspondence * ctx.options.max_correspondence;
  pairs->clear();
  *sum2 = 0;
  for (const auto& s : ctx.scene_W) {
    const Eigen::Vector3d q = X_PW * s;
    double d2 = 0;
    const int m = ctx.model.tree.Nearest(q, &d2, max2);
    if (m < 0) continue;
    double w = 1.0;
    if (ctx.sensor) w = 1.0 / ctx.sensor->NormalVariance(s, X_WP.linear() * ctx.model.model.normals[m]);
    pairs->push_back({q, m, w});
    *sum2 += d2;
  }
}

// The step (in the model frame) that best moves q onto the model: point to point (Horn/SVD).
Eigen::Isometry3d StepPointToPoint(const ModelIndex& model, const std::vector<Pair>& pairs) {
  Eigen::Vector3d cq = Eigen::Vector3d::Zero(), cm = Eigen::Vector3d::Zero();
  for (const Pair& p : pairs) {
    cq += p.q;
    cm += model.model.points[p.m];
  }
  cq /= pairs.size();
  cm /= pairs.size();
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  for (const Pair& p : pairs) H += (p.q - cq) * (model.model.points[p.m] - cm).transpose();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d R = svd.matrixV() * svd.matrixU().transpose();
  if (R.determinant() < 0) {
    Eigen::Matrix3d V = svd.matrixV();
    V.col(2) *= -1;
    R = V * svd.matrixU().transpose();
  }
  Eigen::Isometry3d step = Eigen::Isometry3d::Identity();
  step.linear() = R;
  step.translation() = cm - R * cq;
  return step;
}

// Point to plane, linearised: minimise sum w ((q + w x q + t - m) . n)^2 over (w, t), plus the
// anchor's horizontal residual, damped so that directions the data does not see (rotation
// about a symmetric part's axis) stay still.
Eigen::Isometry3d StepPointToPlane(const Context& ctx, const std::vector<Pair>& pairs,
                                   const Eigen::Isometry3d& X_WP, double mse) {
  Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
  for (const Pair& p : pairs) {
    const Eigen::Vector3d& m = ctx.model.model.points[p.m];
    const Eigen::Vector3d& n = ctx.model.model.normals[p.m];
    Eigen::Matrix<double, 6, 1> J;
    J.head<3>() = p.q.cross(n);
    J.tail<3>() = n;
    const double r = (p.q - m).dot(n);
    A += p.w * J * J.transpose();
    b -= p.w * J * r;
  }
  if (const IcpAnchor* anchor = ctx.anchor) {
    // the step moves model-frame points q to q + w x q + t; the anchor's target, moved so,
    // should meet the anchor point in the two horizontal directions
    const Eigen::Isometry3d X_PW = X_WP.inverse();
    const Eigen::Vector3d h = X_PW * anchor->target_W;
    const Eigen::Vector3d up = X_PW.linear() * anchor->up_W;
    // against unweighted residuals a prior of 1/sigma^2 weighs mse/sigma^2
    const double weight = (ctx.sensor ? 1.0 : mse) / (anchor->sigma * anchor->sigma);
    const Eigen::Vector3d e1 = up.unitOrthogonal(), e2 = up.cross(e1);
    const double scale = anchor->sigma / anchor->vertical_sigma;
    const Eigen::Vector3d dirs[3] = {e1, e2, up};
    const double weights[3] = {weight, weight, weight * scale * scale};
    for (int k = 0; k < 3; ++k) {
      Eigen::Matrix<double, 6, 1> J;
      J.head<3>() = h.cross(dirs[k]);
      J.tail<3>() = dirs[k];
      const double r = (h - anchor->p_P).dot(dirs[k]);
      A += weights[k] * J * J.transpose();
      b -= weights[k] * J * r;
    }
  }
  const double damping = 1e-6 * (A.trace() / 6 + 1e-12);
  A.diagonal().array() += damping;
  const Eigen::Matrix<double, 6, 1> x = A.ldlt().solve(b);
  Eigen::Isometry3d step = Eigen::Isometry3d::Identity();
  const double angle = x.head<3>().norm();
  if (angle > 0) step.linear() = Eigen::AngleAxisd(angle, x.head<3>() / angle).toRotationMatrix();
  step.translation() = x.tail<3>();
  return step;
}

}  // namespace

// small across the line of sight, the stereo depth error along it
double IcpSensor::NormalVariance(const Eigen::Vector3d& p_W, const Eigen::Vector3d& n_W) const {
  const Eigen::Vector3d ray = p_W - camera_W;
  const double z = ray.norm();
  const double depth = depth_sigma_1m * z * z;
  const double lateral = lateral_sigma_px * z / fx;
  const double c = n_W.dot(ray) / z;
  return lateral * lateral + (depth * depth - lateral * lateral) * c * c;
}

Eigen::Vector3d IcpAnchor::Residuals(const Eigen::Isometry3d& X_WP) const {
  const Eigen::Vector3d d = X_WP * p_P - target_W;
  const Eigen::Vector3d e1 = up_W.unitOrthogonal(), e2 = up_W.cross(e1);
  return {d.dot(e1) / sigma, d.dot(e2) / sigma, d.dot(up_W) / vertical_sigma};
}

void ScoreAlignment(const ModelIndex& model, const std::vector<Eigen::Vector3d>& scene_W,
                    const Eigen::Isometry3d& X_WP, double max_correspondence, double* rmse,
                    double* inlier_fraction) {
  IcpOptions options;
  options.max_correspondence = max_correspondence;
  const Context ctx{model, scene_W, options, nullptr, nullptr};
  std::vector<Pair> pairs;
  double sum2 = 0;
  Match(ctx, X_WP, &pairs, &sum2);
  *rmse = pairs.empty() ? INFINITY : std::sqrt(sum2 / pairs.size());
  *inlier_fraction = scene_W.empty() ? 0.0 : double(pairs.size()) / scene_W.size();
}

IcpResult AlignModel(const ModelIndex& model, const std::vector<Eigen::Vector3d>& scene_W,
                     const Eigen::Isometry3d& X_WP_start, const IcpOptions& options,
                     const IcpAnchor* anchor, const IcpSensor* sensor) {
  const Context ctx{model, scene_W, options, anchor, sensor};
  IcpResult result;
  result.X_WP = X_WP_start;
  std::vector<Pair> pairs;
  pairs.reserve(scene_W.size());
  double previous_mse = INFINITY;
  result.stop_rule = "iterations";
  for (int it = 0; it < options.max_iterations; ++it) {
    double sum2 = 0;
    Match(ctx, result.X_WP, &pairs, &sum2);
    if (pairs.size() < 3) {
      result.stop_rule = "no correspondences";
      break;
    }
    const double mse = sum2 / pairs.size();
    if (std::fabs(previous_mse - mse) < options.mse_change) {
      result.stop_rule = "mse";
      break;
    }
    previous_mse = mse;
    const Eigen::Isometry3d step = options.variant == IcpKind::kPointToPlane
                                       ? StepPointToPlane(ctx, pairs, result.X_WP, mse)
                                       : StepPointToPoint(model, pairs);
    // the step maps model-frame scene points onto the model: X_PW' = step * X_PW
    result.X_WP = result.X_WP * step.inverse();
    result.iterations = it + 1;
    const double change = Eigen::AngleAxisd(step.linear()).angle() + step.translation().norm();
    if (change < options.transformation_epsilon) {
      result.stop_rule = "transformation";
      break;
    }
  }
  ScoreAlignment(model, scene_W, result.X_WP, options.max_correspondence, &result.rmse,
                 &result.inlier_fraction);
  return result;
}

}  // namespace traytwin::perception

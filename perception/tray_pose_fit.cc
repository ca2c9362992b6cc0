// The precise fit of the tray's pose: robust Gauss-Newton over the depth points on the top face
// (their depth against the face's along their lines of sight) and the edges found along the
// predicted hole rims and outline (their distance from the predicted edge along its normal).

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>

#include "common/errors.h"
#include "perception/skew.h"
#include "perception/tray_localisation_internal.h"

namespace traytwin::perception::tray_internal {
namespace {

// The unknowns: the pose's perturbation (rotation, translation, tray frame) and the depth
// edges' common offset along their normals, pixels. Depth edges lie off the rim by what their
// pixels' dropout and jitter do and by what is seen just inside a rim (a part's side a few
// millimetres down reads as the face); the offset takes that up rather than the pose. (The
// colour edges need none: a rendered or sampled image puts a step anywhere between two pixel
// centres with equal chance, and their midpoint is where FindEdge places it.)
constexpr int kUnknowns = 7;
constexpr int kDepthOffset = 6;
using Row = Eigen::Matrix<double, 1, kUnknowns>;
using Vector6 = Eigen::Matrix<double, 6, 1>;
using VectorN = Eigen::Matrix<double, kUnknowns, 1>;
using Matrix6 = Eigen::Matrix<double, 6, 6>;
using MatrixN = Eigen::Matrix<double, kUnknowns, kUnknowns>;
// Prior on that offset: within a pixel.
constexpr double kEdgeOffsetPx = 1.0;
// A group of edges needs this many to tell its spread; and its spread is taken as no less than
// this, the sub-pixel accuracy of an edge seen by 8-bit grey levels.
constexpr int kMinGroup = 8;
constexpr double kMinEdgeSigmaPx = 0.05;

// The residuals fall in groups of their own noise: colour edges, depth edges, face points.
int GroupOf(Kind kind) { return kind == kFace ? 2 : kind == kRimDepth ? 1 : 0; }
constexpr int kGroups = 3;

// The robust least-squares system of the observations at one pose.
struct NormalEquations {
  MatrixN H = MatrixN::Zero();
  VectorN b = VectorN::Zero();
  std::array<int, 4> used{};          // by kind
  std::array<double, kGroups> rms{};  // pixels, pixels, metres
};

class Problem {
 public:
  // A face point's residual is its depth less the face's depth along its pixel's line of sight:
  // the sensor's noise lies along that line, and the face's depth there depends on the pose alone
  // (a residual whose derivative held the noisy point would tilt the fit). Weights are taken at
  // `X_CT`, the round's start, and held for the round.
  Problem(const FitInputs& in, const Observations& obs, const Eigen::Isometry3d& X_CT,
          const double* depth_offset)
      : in_(in), obs_(obs), depth_offset_(depth_offset) {
    const CameraIntrinsics& k = in_.frame.camera.intrinsics;
    const size_t n = obs_.face.size();
    face_ray_.resize(n);
    face_sigma_.resize(n);
    face_error_.resize(n);
    const Eigen::Vector3d normal = X_CT.linear().col(2);
    const double offset = normal.dot(X_CT.translation());
    for (size_t i = 0; i < n; ++i) {
      const DepthPoint& d = *obs_.face[i];
      face_ray_[i] = k.BackProject(d.u, d.v, 1.0);
      const double z_face = offset / normal.dot(face_ray_[i]);
      face_sigma_[i] = in_.noise.AxialSigma(z_face, k.fx);
      face_error_[i] = (d.p_C.z() - z_face) / face_sigma_[i];
    }
    EvaluateEdges(X_CT);
  }

  // Robust scales of each group's residuals at the round's start: 1.4826 median absolute value.
  std::array<double, kGroups> Scales() const {
    std::array<std::vector<double>, kGroups> a;
    for (size_t i = 0; i < obs_.edges.size(); ++i) {
      a[GroupOf(obs_.edges[i].kind)].push_back(std::abs(edge_error_[i]));
    }
    for (double e : face_error_) a[2].push_back(std::abs(e));
    std::array<double, kGroups> scale;
    for (int g = 0; g < kGroups; ++g) scale[g] = 1.4826 * Median(&a[g]);
    return scale;
  }

  // Tukey-weighted normal equations at `X_CT`, each group's residuals in units of their own
  // weighted spread (`scale` cuts them).
  NormalEquations Build(const Eigen::Isometry3d& X_CT, const std::array<double, kGroups>& scale) {
    if (face_weight_.empty()) WeighFace(scale[2]);
    EvaluateEdges(X_CT);
    const double c = in_.options.tukey_constant;
    NormalEquations ne;
    ne.used[kFace] = face_used_;
    ne.rms[2] = face_rms_;
    std::array<double, 2> sum_w{}, sum_wr2{};
    std::array<int, 2> count{};
    std::vector<double> w(obs_.edges.size());
    for (size_t i = 0; i < obs_.edges.size(); ++i) {
      const int g = GroupOf(obs_.edges[i].kind);
      w[i] = obs_.edges[i].weight * TukeyWeight(edge_error_[i] / scale[g], c);
      if (w[i] <= 0) continue;
      ++count[g];
      sum_w[g] += w[i];
      sum_wr2[g] += w[i] * edge_error_[i] * edge_error_[i];
    }
    // a group too small to tell its own spread is left out
    std::array<double, 2> variance;
    for (int g = 0; g < 2; ++g) {
      variance[g] = count[g] >= kMinGroup
                        ? std::max(sum_wr2[g] / sum_w[g], kMinEdgeSigmaPx * kMinEdgeSigmaPx)
                        : 0;
      ne.rms[g] = std::sqrt(variance[g]);
    }
    for (size_t i = 0; i < obs_.edges.size(); ++i) {
      if (variance[GroupOf(obs_.edges[i].kind)] == 0) w[i] = 0;
      if (w[i] > 0) ++ne.used[obs_.edges[i].kind];
    }
    ne.H(kDepthOffset, kDepthOffset) = 1 / (kEdgeOffsetPx * kEdgeOffsetPx);
    ne.b(kDepthOffset) -= *depth_offset_ / (kEdgeOffsetPx * kEdgeOffsetPx);
    for (size_t i = 0; i < obs_.edges.size(); ++i) {
      if (w[i] <= 0) continue;
      const double wi = w[i] / variance[GroupOf(obs_.edges[i].kind)];
      ne.H += wi * edge_row_[i].transpose() * edge_row_[i];
      ne.b -= wi * edge_row_[i].transpose() * edge_error_[i];
    }
    // the face points' share, linear over a round's small steps: from where it was taken
    if (!face_linearised_) LineariseFace(X_CT);
    const Eigen::Matrix3d turn = X_face_.linear().transpose() * X_CT.linear();
    const Eigen::Vector3d rotation =
        Eigen::AngleAxisd(turn).angle() * Eigen::AngleAxisd(turn).axis();
    const Eigen::Vector3d move =
        X_face_.linear().transpose() * (X_CT.translation() - X_face_.translation());
    const Eigen::Vector3d stepped(rotation.x(), rotation.y(), move.z());
    const Eigen::Matrix3d& Hf = face_H_;
    const Eigen::Vector3d bf = face_b_ - face_H_ * stepped;
    const int at[3] = {0, 1, 5};
    for (int i = 0; i < 3; ++i) {
      ne.b(at[i]) += bf(i);
      for (int j = 0; j < 3; ++j) ne.H(at[i], at[j]) += Hf(i, j);
    }
    return ne;
  }

 private:
  // The face points' normal equations at `X_CT` over rotation x, y and lift: the face's depth
  // z = offset / (normal . ray) moves as (q_y, -q_x, 1) / (normal . ray), q the point of the
  // face on the line of sight.
  void LineariseFace(const Eigen::Isometry3d& X_CT) {
    const Eigen::Matrix3d R = X_CT.linear();
    const Eigen::Vector3d normal = R.col(2);
    const double offset = normal.dot(X_CT.translation());
    face_H_.setZero();
    face_b_.setZero();
    for (size_t i = 0; i < face_weight_.size(); ++i) {
      if (face_weight_[i] <= 0) continue;
      const double along = normal.dot(face_ray_[i]);
      const double z_face = offset / along;
      const Eigen::Vector3d q = R.transpose() * (z_face * face_ray_[i] - X_CT.translation());
      const Eigen::Vector3d row = Eigen::Vector3d(q.y(), -q.x(), 1) / (-along * face_sigma_[i]);
      const double error = (obs_.face[i]->p_C.z() - z_face) / face_sigma_[i];
      face_H_ += face_weight_[i] * row * row.transpose();
      face_b_ -= face_weight_[i] * row * error;
    }
    X_face_ = X_CT;
    face_linearised_ = true;
  }

  // Tukey weights of the face points, over the variance of their weighted residuals.
  void WeighFace(double scale) {
    const double c = in_.options.tukey_constant;
    double sum_w = 0, sum_wr2 = 0, sum_wm2 = 0;
    face_weight_.resize(face_error_.size());
    for (size_t i = 0; i < face_error_.size(); ++i) {
      face_weight_[i] = TukeyWeight(face_error_[i] / scale, c);
      if (face_weight_[i] <= 0) continue;
      ++face_used_;
      const double e2 = face_error_[i] * face_error_[i];
      sum_w += face_weight_[i];
      sum_wr2 += face_weight_[i] * e2;
      sum_wm2 += face_weight_[i] * e2 * face_sigma_[i] * face_sigma_[i];
    }
    // no finer than a tenth of the modelled noise: an ideal depth image's residuals can all be
    // 0 (a plane rendered exactly and quantised alike), which would weigh the face infinitely
    const double variance = sum_w > 0 ? std::max(sum_wr2 / sum_w, 0.01) : 1;
    face_rms_ = sum_w > 0 ? std::sqrt(sum_wm2 / sum_w) : 0;
    for (double& w : face_weight_) w /= variance;
  }

  void EvaluateEdges(const Eigen::Isometry3d& X_CT) {
    const CameraIntrinsics& k = in_.frame.camera.intrinsics;
    const Eigen::Matrix3d R = X_CT.linear();
    edge_row_.resize(obs_.edges.size());
    edge_error_.resize(obs_.edges.size());
    for (size_t i = 0; i < obs_.edges.size(); ++i) {
      const EdgeSeen& e = obs_.edges[i];
      const Eigen::Vector3d p = X_CT * e.p_T;
      Eigen::Matrix<double, 2, 3> J;
      J << k.fx / p.z(), 0, -k.fx * p.x() / (p.z() * p.z()), 0, k.fy / p.z(),
          -k.fy * p.y() / (p.z() * p.z());
      Eigen::Matrix<double, 3, 6> dp;
      dp.leftCols<3>() = -R * Skew(e.p_T);
      dp.rightCols<3>() = R;
      edge_row_[i] << e.normal.transpose() * J * dp, e.kind == kRimDepth ? 1.0 : 0.0;
      edge_error_[i] =
          e.normal.dot(k.Project(p) - e.at) + (e.kind == kRimDepth ? *depth_offset_ : 0.0);
    }
  }

  const FitInputs& in_;
  const Observations& obs_;
  const double* depth_offset_;
  std::vector<Row> edge_row_;
  std::vector<double> edge_error_;
  std::vector<Eigen::Vector3d> face_ray_;
  std::vector<double> face_error_, face_sigma_, face_weight_;
  bool face_linearised_ = false;
  Eigen::Isometry3d X_face_ = Eigen::Isometry3d::Identity();
  Eigen::Matrix3d face_H_ = Eigen::Matrix3d::Zero();
  Eigen::Vector3d face_b_ = Eigen::Vector3d::Zero();
  int face_used_ = 0;
  double face_rms_ = 0;
};

}  // namespace

std::pair<double, double> PoseSigmas(const Eigen::Matrix<double, 6, 6>& covariance) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> rot(covariance.topLeftCorner<3, 3>());
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> pos(covariance.bottomRightCorner<3, 3>());
  return {std::sqrt(std::max(0.0, pos.eigenvalues()(2))),
          std::sqrt(std::max(0.0, rot.eigenvalues()(2)))};
}

Eigen::Isometry3d Perturbed(const Eigen::Isometry3d& X, const Vector6& d) {
  Eigen::Isometry3d step = Eigen::Isometry3d::Identity();
  const double angle = d.head<3>().norm();
  if (angle > 0) step.linear() = Eigen::AngleAxisd(angle, d.head<3>() / angle).toRotationMatrix();
  step.translation() = d.tail<3>();
  return X * step;
}

PoseFit FitTrayPose(const FitInputs& in, const Eigen::Isometry3d& X_CT_start, double uncertainty) {
  PoseFit out;
  const TrayLocalisationOptions& o = in.options;
  const CameraIntrinsics& k = in.frame.camera.intrinsics;
  const std::vector<EdgeModel> models = EdgeModels(in.shape, X_CT_start, k, in.noise, o);
  const double lever = in.shape.HalfDiagonal();
  Eigen::Isometry3d X = X_CT_start;
  // rounds with a quarter of the face's points until the edges stay, then one with all of them
  int face_stride = o.iterations > 1 ? 4 : 1;
  double depth_offset = 0;  // pixels
  for (int round = 0; round < o.iterations; ++round) {
    // the first window takes in the coarse step's error, later ones what is left of it
    const double px_per_m = k.fx / std::max(1e-3, X.translation().z() - lever);
    const double window_px = uncertainty * px_per_m + kEdgeSidePx;
    // until the last round the face's points are taken roughly (the pose may still be off by
    // more than the holes' webs), then by their lines of sight, which the noise does not move
    const Observations obs =
        Observe(in, X, models, window_px, face_stride == 1 ? uncertainty : -1.0, face_stride);
    Problem problem(in, obs, X, &depth_offset);
    std::array<double, kGroups> scale = problem.Scales();
    for (int g = 0; g < 2; ++g) scale[g] = round == 0 ? window_px / 3 : std::max(scale[g], 0.02);
    scale[2] = std::max(scale[2], 1e-3);
    // Gauss-Newton on these observations until a step moves the tray under the tolerance (ten
    // steps at most: from a good start two or three do)
    double moved_px = 0;
    NormalEquations ne;
    Eigen::LDLT<MatrixN> ldlt;
    for (int step_count = 0; step_count < 10; ++step_count) {
      ne = problem.Build(X, scale);
      ldlt.compute(ne.H);
      const VectorN solution = ldlt.solve(ne.b);
      if (ldlt.info() != Eigen::Success || !ldlt.isPositive() || !solution.allFinite()) break;
      const Vector6 step = solution.head<6>();
      X = Perturbed(X, step);
      depth_offset += solution(kDepthOffset);
      const double step_px = (step.tail<3>().norm() + step.head<3>().norm() * lever) * px_per_m;
      moved_px += step_px;
      if (step_px < o.step_tolerance_px) break;
    }
    out.rim_points = ne.used[kRimColour] + ne.used[kRimDepth];
    out.outline_points = ne.used[kOutline];
    out.plane_points = ne.used[kFace];
    out.edge_samples = obs.searched;
    out.edge_rms_px = ne.rms[0];
    out.plane_rms = ne.rms[2];
    const int needed = static_cast<int>(std::ceil(o.min_edge_fraction * obs.searched));
    if (out.rim_points + out.outline_points < std::max(needed, 3)) {
      out.reason = Format(
          "only %.0f of the predicted rim and outline samples found their edge "
          "(at least %.0f needed)",
          out.rim_points + out.outline_points, std::max(needed, 3));
      return out;
    }
    out.covariance = ldlt.solve(MatrixN::Identity()).topLeftCorner<6, 6>();
    if (ldlt.info() != Eigen::Success || !ldlt.isPositive() || !out.covariance.allFinite()) {
      out.reason = "the edges found do not fix the tray's pose";
      return out;
    }
    const auto [position_sigma, rotation_sigma] = PoseSigmas(out.covariance);
    uncertainty =
        std::max(o.inlier_sigmas * (position_sigma + rotation_sigma * lever), moved_px / px_per_m);
    // the same edges would be found again
    if (face_stride == 1) break;
    if ((round >= 1 && moved_px < 0.1) || round + 2 == o.iterations) face_stride = 1;
  }
  out.ok = true;
  out.X_CT = X;
  return out;
}

}  // namespace traytwin::perception::tray_internal

#include "perception/icp.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

#include "perception/skew.h"

namespace traytwin::perception {
namespace {

struct Pair {
  Eigen::Vector3d q;  // scene point in the model frame
  SurfacePoint m;     // its model point
  double w;           // weight of its point-to-plane residual (1 / variance, or 1)
  Eigen::Vector3d u =
      Eigen::Vector3d::Zero();  // its line of sight (model frame), with a shared shift
};

struct Context {
  const ModelIndex& model;
  const std::vector<Eigen::Vector3d>& scene_W;
  const IcpRules& rules;
  const IcpAnchor* anchor;
  const IcpSensor* sensor;
  std::vector<int>* hints = nullptr;  // each scene point's last model point, to search from
  // with a shared shift estimated: its current value and each sample's line of sight (world)
  double* shift = nullptr;
  const std::vector<Eigen::Vector3d>* rays = nullptr;
};

// The shared shift's terms of the point-to-plane system: the residuals' derivative along it
// (c: cross terms with the pose, a: its own, with its prior) and its right-hand side.
struct ShiftTerms {
  Eigen::Matrix<double, 6, 1> c = Eigen::Matrix<double, 6, 1>::Zero();
  double a = 0;
  double b = 0;
};

bool EstimatesShift(const Context& ctx) { return ctx.shift && ctx.rays; }

// Unit lines of sight from the camera to each sample.
std::vector<Eigen::Vector3d> Rays(const std::vector<Eigen::Vector3d>& scene_W,
                                  const Eigen::Vector3d& camera_W) {
  std::vector<Eigen::Vector3d> rays(scene_W.size());
  for (size_t i = 0; i < scene_W.size(); ++i) rays[i] = (scene_W[i] - camera_W).normalized();
  return rays;
}

// Correspondences of the scene (in the model frame) within the distance limit.
void Match(const Context& ctx, const Eigen::Isometry3d& X_WP, std::vector<Pair>* pairs,
           double* sum2) {
  const Eigen::Isometry3d X_PW = X_WP.inverse();
  const double max2 = ctx.rules.max_correspondence * ctx.rules.max_correspondence;
  pairs->clear();
  *sum2 = 0;
  const bool shifted = EstimatesShift(ctx);
  // where the matcher's window puts each sample's surface, at this pose
  const WindowBlend* blend = ctx.sensor ? ctx.sensor->blend : nullptr;
  std::vector<Eigen::Vector3d> moved, blended;
  if (shifted) {
    moved.resize(ctx.scene_W.size());
    for (size_t i = 0; i < moved.size(); ++i)
      moved[i] = ctx.scene_W[i] + *ctx.shift * (*ctx.rays)[i];
  }
  const std::vector<Eigen::Vector3d>& samples = shifted ? moved : ctx.scene_W;
  if (blend) blend->Offsets(X_WP, samples, &blended);
  for (size_t i = 0; i < samples.size(); ++i) {
    const Eigen::Vector3d ray = shifted ? (*ctx.rays)[i] : Eigen::Vector3d::Zero();
    const Eigen::Vector3d b = blend ? blended[i] : Eigen::Vector3d::Zero();
    const Eigen::Vector3d s = samples[i] - b;
    const Eigen::Vector3d q = X_PW * s;
    double d2 = 0;
    SurfacePoint m;
    if (!ctx.model.Nearest(q, max2, ctx.hints ? &(*ctx.hints)[i] : nullptr, &m, &d2)) continue;
    double w = 1.0;
    Eigen::Vector3d q_expected = q;
    if (ctx.sensor) {
      const IcpSensor::Expectation e = ctx.sensor->Expect(s, m, X_WP, b);
      w = 1.0 / e.normal_variance;
      q_expected = X_PW * (s - e.offset_W);
    }
    pairs->push_back({q_expected, m, w, X_PW.linear() * ray});
    *sum2 += d2;
  }
}

// RMS distance of the correspondences and the share of the scene's points that found one.
void Score(const std::vector<Pair>& pairs, double sum2, size_t scene_points, double* rmse,
           double* inlier_fraction) {
  *rmse = pairs.empty() ? INFINITY : std::sqrt(sum2 / pairs.size());
  *inlier_fraction = scene_points == 0 ? 0.0 : double(pairs.size()) / scene_points;
}

// The step (in the model frame) that best moves q onto the model: point to point (Horn/SVD).
Eigen::Isometry3d StepPointToPoint(const std::vector<Pair>& pairs) {
  Eigen::Vector3d cq = Eigen::Vector3d::Zero(), cm = Eigen::Vector3d::Zero();
  for (const Pair& p : pairs) {
    cq += p.q;
    cm += p.m.point;
  }
  cq /= pairs.size();
  cm /= pairs.size();
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  for (const Pair& p : pairs) H += (p.q - cq) * (p.m.point - cm).transpose();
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
// about a symmetric part's axis) stay still. With the sensor's noise, each residual in standard
// deviations z also gets Cauchy's robust weight 1 / (1 + z^2 / c^2): a sample whose depth came
// from behind the part's outline (stereo fattens edges) lies many standard deviations off the
// side it is matched to and hardly counts, where a hard distance gate would either let it pull
// or, made tight enough to keep it out, drop the noisy samples of a far part.
// The normal equations of the point-to-plane step (model frame).
// With a shared shift estimated (EstimatesShift), the shift is eliminated: A and b are the
// pose's system with it marginalised (Schur complement), and `shift` its terms.
void PointToPlaneSystem(const Context& ctx, const std::vector<Pair>& pairs,
                        const Eigen::Isometry3d& X_WP, double mse,
                        Eigen::Matrix<double, 6, 6>* A_out, Eigen::Matrix<double, 6, 1>* b_out,
                        double* chi2, ShiftTerms* shift = nullptr) {
  ShiftTerms local;
  ShiftTerms& st = shift ? *shift : local;
  st = ShiftTerms{};
  const bool shifted = EstimatesShift(ctx);
  Eigen::Matrix<double, 6, 6>& A = *A_out;
  Eigen::Matrix<double, 6, 1>& b = *b_out;
  A.setZero();
  b.setZero();
  *chi2 = 0;
  for (const Pair& p : pairs) {
    const Eigen::Vector3d& m = p.m.point;
    const Eigen::Vector3d& n = p.m.normal;
    Eigen::Matrix<double, 6, 1> J;
    J.head<3>() = p.q.cross(n);
    J.tail<3>() = n;
    const double r = (p.q - m).dot(n);
    const double w = ctx.sensor ? p.w / (1 + p.w * r * r / (kCauchy * kCauchy)) : p.w;
    A += w * J * J.transpose();
    b -= w * J * r;
    *chi2 += w * r * r;
    if (shifted) {
      // the residual's change as the sample moves along its line of sight
      const double g = p.u.dot(n);
      st.c += w * J * g;
      st.a += w * g * g;
      st.b -= w * g * r;
    }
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
    // past the hole's largest lean: the lean of the axis (z) from up, which the step turns
    // as it turns up by w: d(lean) = -(s / sin(lean)) w . (up x z), s the axis' sense
    const double c = up.z();
    const double sense = c < 0 ? -1.0 : 1.0;
    const double lean = std::acos(std::min(1.0, sense * c));
    if (lean > anchor->max_lean && lean > 1e-6) {
      Eigen::Matrix<double, 6, 1> J = Eigen::Matrix<double, 6, 1>::Zero();
      J.head<3>() = -(sense / std::sin(lean)) * up.cross(Eigen::Vector3d::UnitZ());
      const double w = (ctx.sensor ? 1.0 : mse) / (anchor->lean_sigma * anchor->lean_sigma);
      A += w * J * J.transpose();
      b -= w * J * (lean - anchor->max_lean);
    }
  }
  if (shifted) {
    // the shift's prior (residuals are in standard deviations here), then its elimination
    const double prior = 1.0 / (ctx.sensor->shared_sigma * ctx.sensor->shared_sigma);
    st.a += prior;
    st.b -= prior * *ctx.shift;
    *chi2 += prior * *ctx.shift * *ctx.shift;
    A -= st.c * st.c.transpose() / st.a;
    b -= st.c * (st.b / st.a);
  }
}

Eigen::Isometry3d StepPointToPlane(const Context& ctx, const std::vector<Pair>& pairs,
                                   const Eigen::Isometry3d& X_WP, double mse) {
  Eigen::Matrix<double, 6, 6> A;
  Eigen::Matrix<double, 6, 1> b;
  double chi2 = 0;
  ShiftTerms shift;
  PointToPlaneSystem(ctx, pairs, X_WP, mse, &A, &b, &chi2, &shift);
  const double damping = 1e-6 * (A.trace() / 6 + 1e-12);
  A.diagonal().array() += damping;
  const Eigen::Matrix<double, 6, 1> x = A.ldlt().solve(b);
  if (EstimatesShift(ctx)) *ctx.shift += (shift.b - shift.c.dot(x)) / shift.a;
  Eigen::Isometry3d step = Eigen::Isometry3d::Identity();
  const double angle = x.head<3>().norm();
  if (angle > 0) step.linear() = Eigen::AngleAxisd(angle, x.head<3>() / angle).toRotationMatrix();
  step.translation() = x.tail<3>();
  return step;
}

// The pose's covariance from the point-to-plane system at the end, as a motion about the part's
// origin in the world. The step x moves the scene's points in the model frame, so the model
// moves by -x: in the world, rotation -R x_w, translation -R x_t.
PoseCovariance Covariance(const Context& ctx, const std::vector<Pair>& pairs,
                          const Eigen::Isometry3d& X_WP, double mse) {
  Eigen::Matrix<double, 6, 6> A;
  Eigen::Matrix<double, 6, 1> b;
  double chi2 = 0;
  PointToPlaneSystem(ctx, pairs, X_WP, mse, &A, &b, &chi2);
  Eigen::Matrix<double, 6, 6> cov;
  if (ctx.sensor) {
    // residuals that spread wider than the noise model says widen it: their robust spread
    std::vector<double> z;
    z.reserve(pairs.size());
    for (const Pair& p : pairs) {
      z.push_back(std::sqrt(p.w) * (p.q - p.m.point).dot(p.m.normal));
    }
    cov = InvertInformation(A) * std::max(1.0, std::pow(RobustSpread(z), 2));
  } else {
    // unweighted residuals: their own spread is the noise
    cov = InvertInformation(A / std::max(mse, 1e-12));
  }
  Eigen::Matrix<double, 6, 6> T = Eigen::Matrix<double, 6, 6>::Zero();
  T.topLeftCorner<3, 3>() = -X_WP.linear();
  T.bottomRightCorner<3, 3>() = -X_WP.linear();
  return T * cov * T.transpose();
}

}  // namespace

IcpRules RulesOf(const IcpOptions& options, const HoleThresholds& thresholds) {
  IcpRules r;
  r.variant = options.variant;
  r.max_iterations = options.max_iterations;
  r.transformation_epsilon = thresholds.transformation_epsilon;
  r.mse_change = thresholds.mse_change;
  r.max_correspondence = thresholds.max_correspondence;
  return r;
}

const char* IcpStopName(IcpStop stop) {
  switch (stop) {
    case IcpStop::kIterations:
      return "iterations";
    case IcpStop::kTransformation:
      return "transformation";
    case IcpStop::kMse:
      return "mse";
    case IcpStop::kNoCorrespondences:
      return "no correspondences";
  }
  return "?";
}

void ScoreAlignment(const ModelIndex& model, const std::vector<Eigen::Vector3d>& scene_W,
                    const Eigen::Isometry3d& X_WP, double max_correspondence, double* rmse,
                    double* inlier_fraction, const IcpSensor* sensor) {
  IcpRules rules;
  rules.max_correspondence = max_correspondence;
  const Context ctx{model, scene_W, rules, nullptr, sensor};
  std::vector<Pair> pairs;
  double sum2 = 0;
  Match(ctx, X_WP, &pairs, &sum2);
  Score(pairs, sum2, scene_W.size(), rmse, inlier_fraction);
}

IcpResult AlignModel(const ModelIndex& model, const std::vector<Eigen::Vector3d>& scene_W,
                     const Eigen::Isometry3d& X_WP_start, const IcpRules& rules,
                     const IcpAnchor* anchor, const IcpSensor* sensor) {
  std::vector<int> hints(scene_W.size(), -1);
  double shift = 0;
  const bool shared = sensor && sensor->shared_sigma > 0;
  const std::vector<Eigen::Vector3d> rays =
      shared ? Rays(scene_W, sensor->camera_W) : std::vector<Eigen::Vector3d>{};
  const Context ctx{model,  scene_W, rules,  anchor,
                    sensor, &hints,  &shift, shared ? &rays : nullptr};
  IcpResult result;
  result.X_WP = X_WP_start;
  std::vector<Pair> pairs;
  pairs.reserve(scene_W.size());
  double previous_mse = INFINITY;
  result.stop_rule = IcpStop::kIterations;
  for (int it = 0; it < rules.max_iterations; ++it) {
    double sum2 = 0;
    Match(ctx, result.X_WP, &pairs, &sum2);
    if (pairs.size() < 3) {
      result.stop_rule = IcpStop::kNoCorrespondences;
      break;
    }
    const double mse = sum2 / pairs.size();
    if (std::fabs(previous_mse - mse) < rules.mse_change) {
      result.stop_rule = IcpStop::kMse;
      break;
    }
    previous_mse = mse;
    const Eigen::Isometry3d step = rules.variant == IcpKind::kPointToPlane
                                       ? StepPointToPlane(ctx, pairs, result.X_WP, mse)
                                       : StepPointToPoint(pairs);
    // the step maps model-frame scene points onto the model: X_PW' = step * X_PW
    result.X_WP = result.X_WP * step.inverse();
    result.iterations = it + 1;
    const double change = Eigen::AngleAxisd(step.linear()).angle() + step.translation().norm();
    if (change < rules.transformation_epsilon) {
      result.stop_rule = IcpStop::kTransformation;
      break;
    }
  }
  // the final pose's correspondences score it and, point to plane, give its covariance
  double sum2 = 0;
  Match(ctx, result.X_WP, &pairs, &sum2);
  Score(pairs, sum2, scene_W.size(), &result.rmse, &result.inlier_fraction);
  if (rules.variant == IcpKind::kPointToPlane && result.stop_rule != IcpStop::kNoCorrespondences &&
      pairs.size() >= 3) {
    result.covariance = Covariance(ctx, pairs, result.X_WP, sum2 / pairs.size());
  }
  result.ray_shift = shift;
  return result;
}

std::vector<Eigen::Vector3d> ShiftAlongRays(const std::vector<Eigen::Vector3d>& scene_W,
                                            const Eigen::Vector3d& camera_W, double shift) {
  std::vector<Eigen::Vector3d> out = Rays(scene_W, camera_W);
  for (size_t i = 0; i < out.size(); ++i) out[i] = scene_W[i] + shift * out[i];
  return out;
}

}  // namespace traytwin::perception

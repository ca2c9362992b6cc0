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

double IcpSensor::RaySigma(const Eigen::Vector3d& p_W) const {
  const Eigen::Vector3d ray = p_W - camera_W;
  const double z = std::max(1e-6, ray.dot(optical_axis_W));
  return noise.AxialSigma(z, fx) * ray.norm() / z;
}

Eigen::Vector3d IcpSensor::SelectionShift(const Eigen::Vector3d& p_W,
                                          const Eigen::Vector3d& m_W) const {
  if (!(clearance > 0)) return Eigen::Vector3d::Zero();
  const Eigen::Vector3d toward = (camera_W - p_W).normalized();
  const double sigma = RaySigma(p_W);
  const double sigma_h = sigma * std::fabs(toward.dot(up_W));
  if (!(sigma_h > 0)) return Eigen::Vector3d::Zero();
  const double a = (clearance - (up_W.dot(m_W) - top_height)) / sigma_h;
  if (a < -6) return Eigen::Vector3d::Zero();
  // the inverse Mills ratio phi(a) / (1 - Phi(a)), its asymptote where the tail underflows
  const double tail = 0.5 * std::erfc(a / std::sqrt(2.0));
  const double lambda = a > 8 ? a + 1 / a : std::exp(-0.5 * a * a) / std::sqrt(2 * M_PI) / tail;
  return sigma * lambda * toward;
}

Eigen::Vector3d IcpSensor::CurvatureShift(const Eigen::Vector3d& p_W,
                                          const Eigen::Vector3d& normal_W,
                                          const Eigen::Vector3d& bend_W) const {
  const double curvature = bend_W.norm();
  if (!(curvature > 0)) return Eigen::Vector3d::Zero();
  const Eigen::Vector3d ray = (p_W - camera_W).normalized();
  const double c = ray.dot(bend_W / curvature);
  const double sigma = RaySigma(p_W);
  const double lateral = lateral_sigma_px * (p_W - camera_W).norm() / fx;
  const double across2 = sigma * sigma * c * c + lateral * lateral * (1 - c * c);
  // a sample `across` off the normal line of a circle of radius R lies sqrt(R^2 + across^2) - R
  // outside it: across^2 / (2 R) while small, no more than `across` when large
  const double radius = 1 / curvature;
  return (std::sqrt(radius * radius + across2) - radius) * normal_W;
}

IcpSensor::Expectation IcpSensor::Expect(const Eigen::Vector3d& p_W, const SurfacePoint& m,
                                         const Eigen::Isometry3d& X_WP,
                                         const Eigen::Vector3d& blend_W) const {
  const Eigen::Vector3d n_W = X_WP.linear() * m.normal;
  const Eigen::Vector3d bent = CurvatureShift(p_W, n_W, X_WP.linear() * m.bend);
  const Eigen::Vector3d ray = p_W - camera_W;
  const double range = ray.norm();
  const double depth = RaySigma(p_W);
  const double lateral = lateral_sigma_px * range / fx;
  const double c = n_W.dot(ray) / range;
  Expectation e;
  e.offset_W = SelectionShift(p_W, X_WP * m.point + blend_W) + bent;
  // the window's weighting by texture (where the dots fall) is unknown: the blend it gives lies
  // anywhere from none to twice the even weighting's, a spread of blend / sqrt(3), and the
  // samples whose windows share those dots share that error (blend_share)
  const double blend = blend_W.squaredNorm() / 3 * blend_share;
  e.normal_variance = lateral * lateral +
                      (depth * depth * noise_share - lateral * lateral + blend) * c * c +
                      bent.squaredNorm();
  e.blend_variance = blend * c * c;
  return e;
}

bool ModelIndex::Nearest(const Eigen::Vector3d& q, double max_dist2, int* hint, SurfacePoint* out,
                         double* dist2) const {
  if (!cylinder) {
    const int m = tree.NearestFrom(hint ? *hint : -1, q, dist2, max_dist2);
    if (hint) *hint = m;
    if (m < 0) return false;
    out->point = model.points[m];
    out->normal = model.normals[m];
    out->bend = model.bend.empty() ? Eigen::Vector3d::Zero() : model.bend[m];
    return true;
  }
  // the closed cylinder: the nearer of the side (at the point's height, held to the ends) and
  // the cap on its side (the point's position held within the rim)
  const double r = cylinder->radius, h = 0.5 * cylinder->length;
  const double rho = q.head<2>().norm();
  const Eigen::Vector2d dir =
      rho > 1e-12 ? Eigen::Vector2d(q.head<2>() / rho) : Eigen::Vector2d(1, 0);
  const Eigen::Vector3d side(r * dir.x(), r * dir.y(), std::clamp(q.z(), -h, h));
  const double end = q.z() >= 0 ? 1.0 : -1.0;
  const double in = std::min(rho, r);
  const Eigen::Vector3d cap(in * dir.x(), in * dir.y(), end * h);
  const double d_side = (q - side).squaredNorm(), d_cap = (q - cap).squaredNorm();
  if (rho > r && std::fabs(q.z()) > h) {
    // beyond the rim on both counts: the rim is nearest, and the residual is the whole offset
    out->point = side;
    out->normal = (q - side).normalized();
    out->bend = Eigen::Vector3d::Zero();
    *dist2 = d_side;
  } else if (d_side < d_cap) {
    out->point = side;
    out->normal = Eigen::Vector3d(dir.x(), dir.y(), 0);
    out->bend = Eigen::Vector3d(-dir.y(), dir.x(), 0) / r;
    *dist2 = d_side;
  } else {
    out->point = cap;
    out->normal = Eigen::Vector3d(0, 0, end);
    out->bend = Eigen::Vector3d::Zero();
    *dist2 = d_cap;
  }
  return *dist2 <= max_dist2;
}

double RobustSpread(std::vector<double> z) {
  if (z.empty()) return 0;
  for (double& x : z) x = std::fabs(x);
  const size_t mid = z.size() / 2;
  std::nth_element(z.begin(), z.begin() + mid, z.end());
  return 1.4826 * z[mid];
}

Eigen::Matrix<double, 6, 6> InvertInformation(const Eigen::Matrix<double, 6, 6>& information) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(
      0.5 * (information + information.transpose()));
  const double largest = eig.eigenvalues().maxCoeff();
  Eigen::Matrix<double, 6, 6> cov = Eigen::Matrix<double, 6, 6>::Zero();
  if (!(largest > 0)) return cov;
  for (int i = 0; i < 6; ++i) {
    const double l = eig.eigenvalues()[i];
    if (l > 1e-10 * largest)
      cov += eig.eigenvectors().col(i) * eig.eigenvectors().col(i).transpose() / l;
  }
  return cov;
}

double GraspUncertainty::SigmaAlong(const Eigen::Vector3d& direction) const {
  return std::sqrt(std::max(0.0, direction.dot(point_covariance * direction)));
}

GraspUncertainty UncertaintyAt(const PoseCovariance& covariance, const Eigen::Isometry3d& X_WP,
                               const Eigen::Vector3d& point_W) {
  // a motion (w, t) about the origin o moves p by w x (p - o) + t and the axis a by w x a
  Eigen::Matrix<double, 3, 6> Jp;
  Jp << -Skew(point_W - X_WP.translation()), Eigen::Matrix3d::Identity();
  Eigen::Matrix<double, 3, 6> Ja = Eigen::Matrix<double, 3, 6>::Zero();
  Ja.leftCols<3>() = -Skew(X_WP.linear().col(2));
  GraspUncertainty u;
  u.point_covariance = Jp * covariance * Jp.transpose();
  const Eigen::Matrix3d axis = Ja * covariance * Ja.transpose();
  u.axis_sigma = std::sqrt(
      std::max(0.0, Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(axis).eigenvalues().maxCoeff()));
  return u;
}

double IcpAnchor::LeanResidual(const Eigen::Isometry3d& X_WP) const {
  const double lean = std::acos(std::min(1.0, std::fabs(X_WP.linear().col(2).dot(up_W))));
  return std::max(0.0, lean - max_lean) / lean_sigma;
}

Eigen::Vector3d IcpAnchor::Residuals(const Eigen::Isometry3d& X_WP) const {
  const Eigen::Vector3d d = X_WP * p_P - target_W;
  const Eigen::Vector3d e1 = up_W.unitOrthogonal(), e2 = up_W.cross(e1);
  return {d.dot(e1) / sigma, d.dot(e2) / sigma, d.dot(up_W) / vertical_sigma};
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

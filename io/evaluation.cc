#include "io/evaluation.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>

#include "common/errors.h"
#include "common/json_reader.h"
#include "common/units.h"
#include "io/detection_metrics.h"
#include "io/pose_errors.h"
#include "io/vsd.h"
#include "perception/kd_tree.h"

namespace traytwin::io {

using perception::GroundTruth;
using perception::KdTree3;
using perception::ModelCloud;
using perception::PartResult;
using perception::PartStatus;
using perception::PartTruth;
using perception::StatusName;
namespace {

Summary3 Summarise(std::vector<double> v) {
  Summary3 s;
  s.count = static_cast<int>(v.size());
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  auto at = [&](double q) {
    const double pos = q * (v.size() - 1);
    const size_t i = static_cast<size_t>(pos);
    return i + 1 < v.size() ? v[i] + (pos - i) * (v[i + 1] - v[i]) : v[i];
  };
  s.median = at(0.5);
  s.p95 = at(0.95);
  s.max = v.back();
  return s;
}

Rate RateOf(int count, int of) { return of > 0 ? Rate(double(count) / of) : std::nullopt; }

nlohmann::json JsonOf(const Rate& r) { return r ? nlohmann::json(*r) : nlohmann::json(); }

// A summary in a unit (`scale` per SI unit); null values for an empty set.
nlohmann::json JsonOf(const Summary3& s, double scale) {
  auto value = [&](double v) { return s.count ? nlohmann::json(v * scale) : nlohmann::json(); };
  return {{"count", s.count},
          {"median", value(s.median)},
          {"p95", value(s.p95)},
          {"max", value(s.max)}};
}

// printf text of a value, "n/a" when there is none.
std::string Text(const char* fmt, const Rate& r) {
  if (!r) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, *r);
  return buf;
}

// "median 0.42 mm, p95 0.90 mm, max 1.20 mm" or "n/a (none posed)".
std::string Text(const Summary3& s, double scale, const char* unit) {
  if (!s.count) return "n/a (no part posed)";
  char buf[160];
  std::snprintf(buf, sizeof buf, "median %.2f %s, p95 %.2f %s, max %.2f %s", s.median * scale, unit,
                s.p95 * scale, unit, s.max * scale, unit);
  return buf;
}

double DistanceToLine(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                      const Eigen::Vector3d& b) {
  const Eigen::Vector3d d = (b - a).normalized();
  const Eigen::Vector3d r = p - a;
  return (r - r.dot(d) * d).norm();
}

double AddS(const ModelCloud& model, const Eigen::Isometry3d& est, const Eigen::Isometry3d& gt) {
  std::vector<Eigen::Vector3d> truth(model.points.size());
  for (size_t i = 0; i < truth.size(); ++i) truth[i] = gt * model.points[i];
  const KdTree3 tree(truth);
  double sum = 0;
  for (const auto& p : model.points) {
    double d2 = 0;
    tree.Nearest(est * p, &d2);
    sum += std::sqrt(d2);
  }
  return sum / model.points.size();
}

}  // namespace

namespace {

// The diameter of the model (BOP): the largest distance between two of its points (of every
// seventh point, which a part's dense cloud allows).
double ModelDiameter(const ModelCloud& model) {
  double diameter = 0;
  for (size_t i = 0; i < model.points.size(); i += 7) {
    for (size_t j = i + 1; j < model.points.size(); j += 7) {
      diameter = std::max(diameter, (model.points[i] - model.points[j]).norm());
    }
  }
  return diameter;
}

// The tray's pose in the camera against the truth's, where both are known, and the detections:
// greedy by score at IoU 0.5 against the visible true boxes.
void ScoreTrayAndDetections(const PosesFile& poses, const GroundTruth& truth, Evaluation* e) {
  if (poses.X_CT && truth.has_poses) {
    const Eigen::Isometry3d X_CT_true = truth.X_WC.inverse() * truth.X_WT;
    const Eigen::Isometry3d off = X_CT_true.inverse() * *poses.X_CT;
    e->tray_scored = true;
    e->tray_position_error = off.translation().norm();
    e->tray_rotation_error = Eigen::AngleAxisd(off.linear()).angle();
  }
  const std::vector<cv::Rect> truth_boxes = VisibleBoxes(truth);
  for (int m : MatchDetections(poses.detections, truth_boxes)) e->detection_tp += m >= 0;
  e->detections = static_cast<int>(poses.detections.size());
  e->detection_recall = RateOf(e->detection_tp, static_cast<int>(truth_boxes.size()));
  e->detection_precision = RateOf(e->detection_tp, e->detections);
}

// MSPD of a posed part through `camera` (true pose in the world); infinite when the part frame's
// origin lies less than `radius` in front of the camera's plane in either pose, where a model
// point may be behind the camera. `radius`: the largest distance of a model point from the
// origin, which the symmetries (turns about the origin) keep.
double PartMspd(const ModelCloud& model, double radius, const perception::CameraInfo& camera,
                const Eigen::Isometry3d& X_WP_est, const Eigen::Isometry3d& X_WP_true,
                const std::vector<Eigen::Isometry3d>& symmetries) {
  const Eigen::Isometry3d X_CW = camera.X_WC.inverse();
  const Eigen::Isometry3d X_CP_est = X_CW * X_WP_est, X_CP_true = X_CW * X_WP_true;
  if (X_CP_est.translation().z() <= radius || X_CP_true.translation().z() <= radius)
    return INFINITY;
  return Mspd(model.points, camera.intrinsics, X_CP_est, X_CP_true, symmetries);
}

// The recall at each threshold of `thresholds` over `present` parts, and the mean of those from
// `first` on (BOP's average recall).
void Recalls(const std::vector<double>& errors, const std::vector<double>& thresholds, int present,
             size_t first, std::vector<Rate>* recall, Rate* average) {
  for (double th : thresholds) {
    const auto below =
        std::count_if(errors.begin(), errors.end(), [&](double x) { return x < th; });
    recall->push_back(RateOf(static_cast<int>(below), present));
  }
  if (present == 0) return;
  double sum = 0;
  for (size_t k = first; k < thresholds.size(); ++k) sum += *(*recall)[k];
  *average = sum / (thresholds.size() - first);
}

// The errors of a posed part against its truth; MSPD when there is a camera, VSD when there is
// the frame's depth as well.
struct PartScorer {
  const ModelCloud& model;
  const perception::CameraInfo* camera;
  const VsdFrame* vsd_frame;
  std::vector<double> vsd_taus;  // fractions of the diameter
  double diameter = 0;
  std::vector<Eigen::Isometry3d> symmetries = AxisSymmetries();
  double radius = 0;  // of the model about the part frame's origin

  void Score(const PartResult& r, const PartTruth& t, PartError* pe) const {
    pe->grasp_error = DistanceToLine(r.grasp.p_W, t.bottom_W, t.top_W);
    pe->axis_error =
        std::acos(std::clamp(r.axis_W.normalized().dot(t.axis_W.normalized()), -1.0, 1.0));
    pe->add_s = AddS(model, r.X_WP, t.X_WP);
    pe->mssd = Mssd(model.points, r.X_WP, t.X_WP, symmetries);
    if (camera) pe->mspd = PartMspd(model, radius, *camera, r.X_WP, t.X_WP, symmetries);
    if (vsd_frame) {
      const Eigen::Isometry3d X_CW = camera->X_WC.inverse();
      pe->vsd = Vsd(*vsd_frame->mesh, camera->intrinsics, X_CW * r.X_WP, X_CW * t.X_WP,
                    *vsd_frame->depth, camera->depth_scale, kBopVsdDelta, vsd_taus, diameter);
    }
  }
};

// VSD's recall at each threshold, averaged over the taus, over the present parts (a part without
// a pose counts as wrong), and their mean (AR_VSD).
void VsdRecalls(const std::vector<PartError>& parts, Evaluation* e) {
  std::vector<double> mean_errors;
  for (const PartError& p : parts) {
    if (!p.present || !p.posed) continue;
    double sum = 0;
    for (double x : p.vsd) sum += x;
    mean_errors.push_back(sum / static_cast<double>(p.vsd.size()));
  }
  e->vsd = Summarise(mean_errors);
  if (e->present == 0) {
    e->vsd_recall.assign(e->vsd_thresholds.size(), Rate());
    return;
  }
  double total = 0;
  for (double theta : e->vsd_thresholds) {
    long correct = 0;
    for (const PartError& p : parts) {
      if (!p.present || !p.posed) continue;
      for (double x : p.vsd) correct += x < theta;
    }
    const double recall =
        static_cast<double>(correct) / (static_cast<double>(e->vsd_taus.size()) * e->present);
    e->vsd_recall.push_back(recall);
    total += recall;
  }
  e->bop_vsd_recall = total / static_cast<double>(e->vsd_thresholds.size());
}

// The summaries and recalls over the posed present parts.
void SummariseParts(const std::vector<PartError>& parts, bool with_mspd, Evaluation* e) {
  std::vector<double> grasp, axis, add_s, mssd, mspd;
  for (const PartError& p : parts) {
    if (!p.present || !p.posed) continue;
    grasp.push_back(p.grasp_error);
    axis.push_back(p.axis_error);
    add_s.push_back(p.add_s);
    mssd.push_back(p.mssd);
    if (std::isfinite(p.mspd)) mspd.push_back(p.mspd);
  }
  e->grasp_error = Summarise(grasp);
  e->axis_error = Summarise(axis);
  e->mssd = Summarise(mssd);
  Rate unused;
  Recalls(add_s, e->thresholds, e->present, 3, &e->add_s_recall, &unused);
  Recalls(mssd, e->thresholds, e->present, 3, &e->mssd_recall, &e->bop_mssd_recall);
  if (!with_mspd) return;
  e->mspd_scored = true;
  e->mspd = Summarise(mspd);
  Recalls(mspd, e->mspd_thresholds, e->present, 0, &e->mspd_recall, &e->bop_mspd_recall);
}

}  // namespace

Evaluation Evaluate(const PosesFile& poses, const GroundTruth& truth, const ModelCloud& model,
                    const perception::CameraInfo* camera, const VsdFrame* vsd_frame) {
  Evaluation e;
  e.diameter = ModelDiameter(model);
  // BOP19: MSSD at 0.05..0.5 of the diameter, MSPD at 5r..50r px, r = image width / 640
  e.thresholds = {1e-3, 2e-3, 3e-3};
  for (int k = 1; k <= 10; ++k) e.thresholds.push_back(0.05 * k * e.diameter);
  if (camera) {
    for (int k = 1; k <= 10; ++k)
      e.mspd_thresholds.push_back(5.0 * k * camera->intrinsics.width / 640);
  }
  PartScorer scorer{model, camera, camera ? vsd_frame : nullptr, {}, e.diameter};
  if (scorer.vsd_frame) {
    const cv::Mat& depth = *vsd_frame->depth;
    const perception::CameraIntrinsics& K = camera->intrinsics;
    if (depth.type() != CV_16UC1 || depth.cols != K.width || depth.rows != K.height)
      throw InputError("", 0, "depth",
                       "the depth image is not 16-bit of the camera's " + std::to_string(K.width) +
                           " x " + std::to_string(K.height) + " px");
    // BOP19: delta 15 mm; tau and theta 0.05..0.5 (tau of the diameter)
    e.vsd_scored = true;
    e.vsd_delta = kBopVsdDelta;
    for (int k = 1; k <= 10; ++k) {
      e.vsd_taus.push_back(k / 20.0);
      e.vsd_thresholds.push_back(k / 20.0);
    }
    scorer.vsd_taus = e.vsd_taus;
  }
  for (const Eigen::Vector3d& p : model.points) scorer.radius = std::max(scorer.radius, p.norm());

  std::map<std::array<int, 2>, const PartTruth*> by_hole;
  for (const PartTruth& t : truth.parts) {
    if (!by_hole.emplace(t.hole, &t).second)
      throw InputError("", 0, "parts", HoleName(t.hole) + " holds two true parts");
  }
  std::set<std::array<int, 2>> listed;
  int posed_any = 0;
  for (const PartResult& r : poses.parts) {
    if (!listed.insert(r.hole).second)
      throw InputError("", 0, "parts", HoleName(r.hole) + " is listed twice in the poses");
    PartError pe;
    pe.hole = r.hole;
    pe.status = StatusName(r.status);
    const auto it = by_hole.find(r.hole);
    pe.present = it != by_hole.end();
    pe.posed = r.status == PartStatus::kOk;
    posed_any += pe.posed;
    if (!pe.present) {
      e.false_found += r.found;
    } else {
      ++e.present;
      e.found += r.found;
      e.posed += pe.posed;
      if (pe.posed) scorer.Score(r, *it->second, &pe);
    }
    e.parts.push_back(pe);
  }
  // a true part the poses do not list is missed
  for (const PartTruth& t : truth.parts) {
    if (listed.count(t.hole)) continue;
    PartError pe;
    pe.hole = t.hole;
    pe.present = true;
    pe.status = "not_listed";
    ++e.present;
    e.parts.push_back(pe);
  }
  e.recall = RateOf(e.posed, e.present);
  e.precision = RateOf(e.posed, posed_any);
  SummariseParts(e.parts, camera != nullptr, &e);
  if (e.vsd_scored) VsdRecalls(e.parts, &e);
  ScoreTrayAndDetections(poses, truth, &e);
  return e;
}

perception::CameraInfo ScoringCamera(const perception::CameraInfo& frame,
                                     const GroundTruth& truth) {
  perception::CameraInfo camera = frame;
  if (truth.has_poses) camera.X_WC = truth.X_WC;
  return camera;
}

nlohmann::json EvaluationToJson(const Evaluation& e) {
  nlohmann::json j;
  j["parts_present"] = e.present;
  j["parts_posed"] = e.posed;
  j["parts_found"] = e.found;
  j["empty_holes_reported_as_parts"] = e.false_found;
  j["recall"] = JsonOf(e.recall);
  j["precision"] = JsonOf(e.precision);
  j["detection"] = {{"boxes", e.detections},
                    {"true_positives", e.detection_tp},
                    {"recall", JsonOf(e.detection_recall)},
                    {"precision", JsonOf(e.detection_precision)},
                    {"iou", 0.5}};
  j["grasp_error_mm"] = JsonOf(e.grasp_error, 1e3);
  j["axis_error_deg"] = JsonOf(e.axis_error, kDegPerRad);
  j["diameter_mm"] = e.diameter * 1e3;
  nlohmann::json add_s = nlohmann::json::array(), mssd = nlohmann::json::array();
  for (size_t i = 0; i < e.thresholds.size(); ++i) {
    add_s.push_back(
        {{"threshold_mm", e.thresholds[i] * 1e3}, {"recall", JsonOf(e.add_s_recall[i])}});
    mssd.push_back({{"threshold_mm", e.thresholds[i] * 1e3}, {"recall", JsonOf(e.mssd_recall[i])}});
  }
  j["add_s"] = add_s;
  j["mssd"] = mssd;
  j["bop_mssd_recall"] = JsonOf(e.bop_mssd_recall);
  j["mssd_mm"] = JsonOf(e.mssd, 1e3);
  // MSPD: null throughout without a camera
  nlohmann::json mspd = nlohmann::json::array();
  for (size_t i = 0; i < e.mspd_thresholds.size(); ++i)
    mspd.push_back({{"threshold_px", e.mspd_thresholds[i]}, {"recall", JsonOf(e.mspd_recall[i])}});
  j["mspd"] = e.mspd_scored ? mspd : nlohmann::json();
  j["mspd_px"] = e.mspd_scored ? JsonOf(e.mspd, 1) : nlohmann::json();
  j["bop_mspd_recall"] = JsonOf(e.bop_mspd_recall);
  // VSD: null throughout without the frame's depth
  nlohmann::json vsd_recall = nlohmann::json::array();
  for (size_t i = 0; i < e.vsd_thresholds.size(); ++i)
    vsd_recall.push_back({{"threshold", e.vsd_thresholds[i]}, {"recall", JsonOf(e.vsd_recall[i])}});
  j["vsd"] = e.vsd_scored ? nlohmann::json({{"delta_mm", e.vsd_delta * 1e3},
                                            {"taus", e.vsd_taus},
                                            {"recall", vsd_recall},
                                            {"mean_error", JsonOf(e.vsd, 1)}})
                          : nlohmann::json();
  j["bop_vsd_recall"] = JsonOf(e.bop_vsd_recall);
  j["tray_pose_error"] =
      e.tray_scored ? nlohmann::json({{"position_mm", e.tray_position_error * 1e3},
                                      {"rotation_deg", e.tray_rotation_error * kDegPerRad}})
                    : nlohmann::json();
  nlohmann::json parts = nlohmann::json::array();
  for (const PartError& p : e.parts) {
    nlohmann::json pj = {
        {"hole", {p.hole[0], p.hole[1]}}, {"present", p.present}, {"status", p.status}};
    if (p.posed && p.present) {
      pj["grasp_error_mm"] = p.grasp_error * 1e3;
      pj["axis_error_deg"] = p.axis_error * kDegPerRad;
      pj["add_s_mm"] = p.add_s * 1e3;
      pj["mssd_mm"] = p.mssd * 1e3;
      if (e.mspd_scored)
        pj["mspd_px"] = std::isfinite(p.mspd) ? nlohmann::json(p.mspd) : nlohmann::json();
      if (e.vsd_scored) pj["vsd"] = p.vsd;
    }
    parts.push_back(pj);
  }
  j["parts"] = parts;
  return j;
}

std::string EvaluationSummary(const Evaluation& e) {
  auto rate = [](const Rate& r) { return Text("%.3f", r); };
  std::string out;
  char buf[400];
  std::snprintf(buf, sizeof buf,
                "  parts: %d present, %d found, %d posed (recall %s, precision %s); %d empty holes "
                "reported as parts\n",
                e.present, e.found, e.posed, rate(e.recall).c_str(), rate(e.precision).c_str(),
                e.false_found);
  out += buf;
  std::snprintf(buf, sizeof buf,
                "  detector: %d boxes, %d true (recall %s, precision %s at IoU 0.5)\n",
                e.detections, e.detection_tp, rate(e.detection_recall).c_str(),
                rate(e.detection_precision).c_str());
  out += buf;
  out += "  grasp point to true axis: " + Text(e.grasp_error, 1e3, "mm") + "\n";
  out += "  axis angle: " + Text(e.axis_error, kDegPerRad, "deg") + "\n";
  std::snprintf(buf, sizeof buf,
                "  ADD-S recall at 1/2/3 mm: %s %s %s; MSSD recall at 1/2/3 mm: %s %s %s; BOP "
                "AR_MSSD (0.05-0.5 x %.1f mm): %s\n",
                rate(e.add_s_recall[0]).c_str(), rate(e.add_s_recall[1]).c_str(),
                rate(e.add_s_recall[2]).c_str(), rate(e.mssd_recall[0]).c_str(),
                rate(e.mssd_recall[1]).c_str(), rate(e.mssd_recall[2]).c_str(), e.diameter * 1e3,
                rate(e.bop_mssd_recall).c_str());
  out += buf;
  out += "  MSSD: " + Text(e.mssd, 1e3, "mm") + "\n";
  if (e.mspd_scored) {
    std::snprintf(buf, sizeof buf, "  MSPD: %s; BOP AR_MSPD (%.1f-%.1f px): %s\n",
                  Text(e.mspd, 1, "px").c_str(), e.mspd_thresholds.front(),
                  e.mspd_thresholds.back(), rate(e.bop_mspd_recall).c_str());
    out += buf;
  }
  if (e.vsd_scored) {
    char spread[96] = "n/a (no part posed)";
    if (e.vsd.count)
      std::snprintf(spread, sizeof spread, "median %.3f, p95 %.3f, max %.3f", e.vsd.median,
                    e.vsd.p95, e.vsd.max);
    std::snprintf(buf, sizeof buf,
                  "  VSD (delta %.0f mm, mean over tau 0.05-0.5 x diameter): %s; BOP AR_VSD: %s\n",
                  e.vsd_delta * 1e3, spread, rate(e.bop_vsd_recall).c_str());
    out += buf;
  }
  if (e.tray_scored) {
    std::snprintf(buf, sizeof buf, "  tray found relative to the camera: %.3f mm, %.3f deg off\n",
                  e.tray_position_error * 1e3, e.tray_rotation_error * kDegPerRad);
    out += buf;
  }
  return out;
}

}  // namespace traytwin::io

#include "perception/evaluation.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "perception/detection_metrics.h"
#include "perception/kd_tree.h"

namespace traytwin::perception {
namespace {

constexpr double kDeg = 180.0 / M_PI;

Summary3 Summarise(std::vector<double> v) {
  Summary3 s;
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

double DistanceToLine(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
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

// Largest point distance, minimised over rotations about the part's axis (1 degree steps).
double Mssd(const ModelCloud& model, const Eigen::Isometry3d& est, const Eigen::Isometry3d& gt) {
  double best = INFINITY;
  for (int k = 0; k < 360; ++k) {
    const Eigen::Isometry3d sym = gt * Eigen::AngleAxisd(k * M_PI / 180, Eigen::Vector3d::UnitZ());
    double worst = 0;
    for (const auto& p : model.points) worst = std::max(worst, (est * p - sym * p).squaredNorm());
    best = std::min(best, worst);
  }
  return std::sqrt(best);
}

}  // namespace

Evaluation Evaluate(const PosesFile& poses, const GroundTruth& truth, const ModelCloud& model) {
  Evaluation e;
  // the diameter of the model (BOP): the largest distance between two of its points
  for (size_t i = 0; i < model.points.size(); i += 7) {
    for (size_t j = i + 1; j < model.points.size(); j += 7) {
      e.diameter = std::max(e.diameter, (model.points[i] - model.points[j]).norm());
    }
  }
  // a coarser model for MSSD's search over rotations
  ModelCloud coarse;
  for (size_t i = 0; i < model.points.size(); i += std::max<size_t>(1, model.points.size() / 500)) {
    coarse.points.push_back(model.points[i]);
  }
  e.thresholds = {1e-3, 2e-3, 3e-3};
  for (int k = 1; k <= 10; ++k) e.thresholds.push_back(0.05 * k * e.diameter);

  std::map<std::array<int, 2>, const PartTruth*> by_hole;
  for (const PartTruth& t : truth.parts) by_hole[t.hole] = &t;
  std::vector<double> grasp, axis, add_s, mssd;
  int posed_any = 0;
  for (const PartResult& r : poses.parts) {
    PartError pe;
    pe.hole = r.hole;
    pe.status = StatusName(r.status);
    const auto it = by_hole.find(r.hole);
    pe.present = it != by_hole.end();
    pe.posed = r.status == PartStatus::kOk;
    posed_any += pe.posed;
    if (!pe.present) {
      e.false_found += r.found;
      e.parts.push_back(pe);
      continue;
    }
    ++e.present;
    e.found += r.found;
    if (pe.posed) {
      const PartTruth& t = *it->second;
      ++e.posed;
      pe.grasp_error = DistanceToLine(r.grasp.p_W, t.bottom_W, t.top_W);
      pe.axis_error = std::acos(std::clamp(r.axis_W.normalized().dot(t.axis_W.normalized()), -1.0, 1.0));
      pe.add_s = AddS(model, r.X_WP, t.X_WP);
      pe.mssd = Mssd(coarse, r.X_WP, t.X_WP);
      grasp.push_back(pe.grasp_error);
      axis.push_back(pe.axis_error);
      add_s.push_back(pe.add_s);
      mssd.push_back(pe.mssd);
    }
    e.parts.push_back(pe);
  }
  e.recall = e.present ? double(e.posed) / e.present : 0;
  e.precision = posed_any ? double(e.posed) / posed_any : 0;
  e.grasp_error = Summarise(grasp);
  e.axis_error = Summarise(axis);
  for (double th : e.thresholds) {
    auto rate = [&](const std::vector<double>& v) {
      return e.present ? double(std::count_if(v.begin(), v.end(), [&](double x) { return x < th; })) / e.present : 0;
    };
    e.add_s_recall.push_back(rate(add_s));
    e.mssd_recall.push_back(rate(mssd));
  }
  for (int k = 0; k < 10; ++k) e.bop_mssd_recall += e.mssd_recall[3 + k] / 10;
  if (poses.X_CT && truth.has_poses) {
    const Eigen::Isometry3d X_CT_true = truth.X_WC.inverse() * truth.X_WT;
    const Eigen::Isometry3d off = X_CT_true.inverse() * *poses.X_CT;
    e.tray_scored = true;
    e.tray_position_error = off.translation().norm();
    e.tray_rotation_error = Eigen::AngleAxisd(off.linear()).angle();
  }

  // detection: greedy by score at IoU 0.5 against the visible true boxes
  const std::vector<cv::Rect> truth_boxes = VisibleBoxes(truth);
  for (int m : MatchDetections(poses.detections, truth_boxes)) e.detection_tp += m >= 0;
  e.detections = static_cast<int>(poses.detections.size());
  e.detection_recall = truth_boxes.empty() ? 0 : double(e.detection_tp) / truth_boxes.size();
  e.detection_precision = e.detections ? double(e.detection_tp) / e.detections : 0;
  return e;
}

nlohmann::json EvaluationToJson(const Evaluation& e) {
  auto mm = [](const Summary3& s) { return nlohmann::json{{"median", s.median * 1e3}, {"p95", s.p95 * 1e3}, {"max", s.max * 1e3}}; };
  auto deg = [](const Summary3& s) { return nlohmann::json{{"median", s.median * kDeg}, {"p95", s.p95 * kDeg}, {"max", s.max * kDeg}}; };
  nlohmann::json j;
  j["parts_present"] = e.present;
  j["parts_posed"] = e.posed;
  j["parts_found"] = e.found;
  j["empty_holes_reported_as_parts"] = e.false_found;
  j["recall"] = e.recall;
  j["precision"] = e.precision;
  j["detection"] = {{"boxes", e.detections}, {"true_positives", e.detection_tp},
                    {"recall", e.detection_recall}, {"precision", e.detection_precision}, {"iou", 0.5}};
  j["grasp_error_mm"] = mm(e.grasp_error);
  j["axis_error_deg"] = deg(e.axis_error);
  j["diameter_mm"] = e.diameter * 1e3;
  nlohmann::json add_s = nlohmann::json::array(), mssd = nlohmann::json::array();
  for (size_t i = 0; i < e.thresholds.size(); ++i) {
    add_s.push_back({{"threshold_mm", e.thresholds[i] * 1e3}, {"recall", e.add_s_recall[i]}});
    mssd.push_back({{"threshold_mm", e.thresholds[i] * 1e3}, {"recall", e.mssd_recall[i]}});
  }
  j["add_s"] = add_s;
  j["mssd"] = mssd;
  j["bop_mssd_recall"] = e.bop_mssd_recall;
  j["tray_pose_error"] = e.tray_scored ? nlohmann::json({{"position_mm", e.tray_position_error * 1e3},
                                                         {"rotation_deg", e.tray_rotation_error * kDeg}})
                                       : nlohmann::json();
  nlohmann::json parts = nlohmann::json::array();
  for (const PartError& p : e.parts) {
    nlohmann::json pj = {{"hole", {p.hole[0], p.hole[1]}}, {"present", p.present}, {"status", p.status}};
    if (p.posed && p.present) {
      pj["grasp_error_mm"] = p.grasp_error * 1e3;
      pj["axis_error_deg"] = p.axis_error * kDeg;
      pj["add_s_mm"] = p.add_s * 1e3;
      pj["mssd_mm"] = p.mssd * 1e3;
    }
    parts.push_back(pj);
  }
  j["parts"] = parts;
  return j;
}

std::string EvaluationSummary(const Evaluation& e) {
  char buf[1200];
  std::snprintf(buf, sizeof buf,
                "  parts: %d present, %d found, %d posed (recall %.3f, precision %.3f); %d empty holes reported as parts\n"
                "  detector: %d boxes, %d true (recall %.3f, precision %.3f at IoU 0.5)\n"
                "  grasp point to true axis: median %.2f mm, p95 %.2f mm, max %.2f mm\n"
                "  axis angle: median %.2f deg, p95 %.2f deg, max %.2f deg\n"
                "  ADD-S recall at 1/2/3 mm: %.3f %.3f %.3f; MSSD recall at 1/2/3 mm: %.3f %.3f %.3f; "
                "BOP AR_MSSD (0.05-0.5 x %.1f mm): %.3f\n",
                e.present, e.found, e.posed, e.recall, e.precision, e.false_found, e.detections,
                e.detection_tp, e.detection_recall, e.detection_precision, e.grasp_error.median * 1e3,
                e.grasp_error.p95 * 1e3, e.grasp_error.max * 1e3, e.axis_error.median * kDeg,
                e.axis_error.p95 * kDeg, e.axis_error.max * kDeg, e.add_s_recall[0], e.add_s_recall[1],
                e.add_s_recall[2], e.mssd_recall[0], e.mssd_recall[1], e.mssd_recall[2], e.diameter * 1e3,
                e.bop_mssd_recall);
  std::string out = buf;
  if (e.tray_scored) {
    std::snprintf(buf, sizeof buf, "  tray found relative to the camera: %.3f mm, %.3f deg off\n",
                  e.tray_position_error * 1e3, e.tray_rotation_error * kDeg);
    out += buf;
  }
  return out;
}

}  // namespace traytwin::perception

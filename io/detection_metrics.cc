#include "io/detection_metrics.h"

#include <algorithm>
#include <numeric>

namespace traytwin::io {

using perception::Detection;
using perception::GroundTruth;
using perception::PartTruth;

double Iou(const cv::Rect& a, const cv::Rect& b) {
  const double inter = (a & b).area();
  const double uni = a.area() + b.area() - inter;
  return uni > 0 ? inter / uni : 0.0;
}

cv::Rect VisibleBox(const PartTruth& t) {
  if (t.bbox[0] < 0) return {};
  return cv::Rect(cv::Point(t.bbox[0], t.bbox[1]), cv::Point(t.bbox[2] + 1, t.bbox[3] + 1));
}

std::vector<cv::Rect> VisibleBoxes(const GroundTruth& truth) {
  std::vector<cv::Rect> out;
  for (const PartTruth& t : truth.parts) {
    if (t.bbox[0] >= 0) out.push_back(VisibleBox(t));
  }
  return out;
}

std::vector<int> MatchDetections(const std::vector<Detection>& detections,
                                 const std::vector<cv::Rect>& truth, double min_iou) {
  std::vector<size_t> order(detections.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return detections[a].score > detections[b].score; });
  std::vector<int> match(detections.size(), -1);
  std::vector<bool> taken(truth.size(), false);
  for (size_t d : order) {
    double best_iou = min_iou;
    for (size_t i = 0; i < truth.size(); ++i) {
      const double iou = taken[i] ? 0 : Iou(detections[d].box, truth[i]);
      if (iou >= best_iou) {
        best_iou = iou;
        match[d] = static_cast<int>(i);
      }
    }
    if (match[d] >= 0) taken[match[d]] = true;
  }
  return match;
}

void DetectionMetrics::Add(const std::vector<Detection>& detections,
                           const std::vector<cv::Rect>& truth, const std::vector<bool>& difficult) {
  ++frames_;
  for (size_t i = 0; i < truth.size(); ++i) truths_ += i < difficult.size() && difficult[i] ? 0 : 1;
  const std::vector<int> match = MatchDetections(detections, truth);
  for (size_t d = 0; d < detections.size(); ++d) {
    const int m = match[d];
    if (m >= 0 && m < static_cast<int>(difficult.size()) && difficult[m]) continue;
    ranked_.emplace_back(detections[d].score, m >= 0);
  }
}

DetectionScores DetectionMetrics::Scores() const {
  DetectionScores s;
  s.frames = frames_;
  s.truths = truths_;
  std::vector<std::pair<double, bool>> ranked = ranked_;
  std::stable_sort(ranked.begin(), ranked.end(),
                   [](const auto& a, const auto& b) { return a.first > b.first; });
  // precision and recall after each detection, then the area under the curve whose precision
  // at each recall is the best precision at that recall or beyond
  std::vector<double> precision, recall;
  int tp = 0;
  for (size_t i = 0; i < ranked.size(); ++i) {
    tp += ranked[i].second;
    precision.push_back(double(tp) / (i + 1));
    recall.push_back(truths_ ? double(tp) / truths_ : 0.0);
    if (ranked[i].first >= threshold_) {
      s.detections = static_cast<int>(i + 1);
      s.true_positives = tp;
    }
  }
  for (int i = static_cast<int>(precision.size()) - 2; i >= 0; --i)
    precision[i] = std::max(precision[i], precision[i + 1]);
  double previous_recall = 0;
  for (size_t i = 0; i < precision.size(); ++i) {
    s.ap50 += (recall[i] - previous_recall) * precision[i];
    previous_recall = recall[i];
  }
  s.recall = truths_ ? double(s.true_positives) / truths_ : 0.0;
  s.precision = s.detections ? double(s.true_positives) / s.detections : 0.0;
  return s;
}

}  // namespace traytwin::io

#pragma once
/// Scoring 2D detections against true boxes as the Pascal VOC benchmark does: detections taken
/// in order of score, each matched to the unmatched true box it overlaps most at IoU >= 0.5;
/// average precision (all-point interpolation of the precision-recall curve) over every frame
/// added, and recall and precision at an operating score threshold.

#include <opencv2/core.hpp>
#include <vector>

#include "perception/detector.h"

namespace traytwin::io {

double Iou(const cv::Rect& a, const cv::Rect& b);

/// A part's visible box from the ground truth (whose bbox corners are inclusive); empty when
/// none of the part shows.
cv::Rect VisibleBox(const perception::PartTruth& part);
/// The visible boxes of a frame's parts, in order, leaving out parts out of view.
std::vector<cv::Rect> VisibleBoxes(const perception::GroundTruth& truth);

/// For each detection, the index of the true box it matched, or -1.
std::vector<int> MatchDetections(const std::vector<perception::Detection>& detections,
                                 const std::vector<cv::Rect>& truth, double min_iou = 0.5);

struct DetectionScores {
  int frames = 0;
  int truths = 0;          ///< true boxes that count (not `difficult`)
  int detections = 0;      ///< at or above the operating threshold
  int true_positives = 0;  ///< at or above the operating threshold
  double ap50 = 0;         ///< average precision at IoU 0.5 over the whole score range
  double recall = 0;       ///< at the operating threshold
  double precision = 0;    ///< at the operating threshold
};

class DetectionMetrics {
 public:
  explicit DetectionMetrics(double operating_threshold) : threshold_(operating_threshold) {}
  /// One frame. A detection matched to a `difficult` true box counts neither way (VOC).
  void Add(const std::vector<perception::Detection>& detections, const std::vector<cv::Rect>& truth,
           const std::vector<bool>& difficult);
  DetectionScores Scores() const;

 private:
  double threshold_;
  int frames_ = 0, truths_ = 0;
  std::vector<std::pair<double, bool>> ranked_;  ///< score, true positive
};

}  // namespace traytwin::io

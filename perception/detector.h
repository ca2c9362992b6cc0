#pragma once
/// 2D part detection behind one small interface: boxes (and masks where the detector has them)
/// with scores. `classical` tells parts from the tray by grey level and height, either polarity,
/// levels from the frame (classical_detector.cc); `oracle` turns the ground
/// truth into detections through an error model, to study how detector quality moves the rest.

#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "perception/coarse_pose.h"
#include "perception/frame.h"
#include "perception/ground_truth.h"
#include "perception/options.h"
#include "perception/tray_prior.h"

namespace traytwin::perception {

struct Detection {
  cv::Rect box;      ///< pixels
  double score = 0;  ///< 0-1
  cv::Mat mask;      ///< CV_8UC1 over `box` (non-zero: part), or empty
};

class Detector {
 public:
  virtual ~Detector() = default;
  virtual const char* name() const = 0;
  virtual std::vector<Detection> Detect(const Frame& frame, const TrayPrior& tray) const = 0;
};

/// The image region where parts of the tray can appear: the projection of the hole grid from
/// the tray surface up to `height` above it, as a filled CV_8UC1 mask.
cv::Mat TrayImageRegion(const Frame& frame, const TrayPrior& tray, double height);

/// Expected image area (pixels) of one upright part seen at the tray's centre.
double ExpectedPartArea(const Frame& frame, const TrayPrior& tray, const PartDims& part);

std::unique_ptr<Detector> MakeClassicalDetector(const ClassicalDetectorOptions& options,
                                                const PartDims& part, double hole_depth);

/// Needs the frame's ground truth (gt.json) and instance mask (mask.png).
std::unique_ptr<Detector> MakeOracleDetector(const OracleDetectorOptions& options,
                                             const GroundTruth& truth, uint64_t seed);

}  // namespace traytwin::perception

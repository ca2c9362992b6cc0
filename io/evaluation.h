#pragma once
/// Scoring a poses.json against the frame's ground truth (gt.json).
///
/// Per part: the distance from the grasp point to the true axis (the line through the part's
/// true axis end points) and the angle between the axes; the BOP benchmark's symmetric pose
/// errors for a part symmetric about its axis: ADD-S (mean distance from each model point in
/// the estimated pose to the nearest model point in the true pose), MSSD (the largest model
/// point distance) and MSPD (the largest distance between the model points' projections in the
/// image, pixels), both minimised over the turns about the axis BOP samples (pose_errors.h).
/// BOP19's recall thresholds: MSSD 0.05, 0.10 .. 0.50 of the object diameter (the largest
/// distance between two model points, 31.6 mm for the 10 x 30 mm pin), MSPD 5r, 10r .. 50r px
/// with r = image width / 640; the average recalls over each list are BOP's AR_MSSD and
/// AR_MSPD. The MSSD thresholds are too coarse for a 17 mm gripper, so its recalls are also
/// given at 1, 2 and 3 mm. Detection: the detector's boxes against the visible ground-truth
/// boxes at IoU 0.5.

#include <array>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "common/mesh.h"
#include "io/poses_io.h"
#include "perception/camera.h"
#include "perception/ground_truth.h"
#include "perception/tray_prior.h"

namespace traytwin::io {

struct PartError {
  std::array<int, 2> hole{};
  bool present = false;  ///< a part stands in the hole (ground truth)
  bool posed = false;    ///< perception gave a pose (status ok)
  std::string status;
  double grasp_error = 0;  ///< metres, from the grasp point to the true axis
  double axis_error = 0;   ///< radians
  double add_s = 0;        ///< metres
  double mssd = 0;         ///< metres
  double mspd = 0;         ///< pixels, when the evaluation had a camera; may be infinite
  /// VSD at each of Evaluation::vsd_taus, when the evaluation had the frame's depth (1: all wrong).
  std::vector<double> vsd;
};

/// Median, 95th percentile and largest of a set of values; all 0 and `count` 0 for an empty
/// set, which the JSON writes as null and the summary as "n/a".
struct Summary3 {
  int count = 0;
  double median = 0, p95 = 0, max = 0;
};

/// A ratio over a set that may be empty (recall with no part present): empty then, written as
/// null and printed as "n/a", never as 0.
using Rate = std::optional<double>;

struct Evaluation {
  /// One per hole of the poses, then one per true part the poses do not list (status
  /// "not_listed": present, not found).
  std::vector<PartError> parts;
  int present = 0;      ///< parts in the tray: every part of the ground truth
  int posed = 0;        ///< present parts given a pose
  int found = 0;        ///< present parts perception found (any status)
  int false_found = 0;  ///< empty holes reported as holding a part
  Rate recall;          ///< posed / present
  Rate precision;       ///< posed present parts / all holes given a pose
  int detections = 0, detection_tp = 0;
  Rate detection_recall, detection_precision;
  Summary3 grasp_error, axis_error;  ///< metres, radians
  double diameter = 0;               ///< of the part model, metres
  std::vector<double> thresholds;    ///< metres: 1, 2, 3 mm, then the BOP fractions of the diameter
  std::vector<Rate> add_s_recall, mssd_recall;  ///< per threshold, over the present parts
  Rate bop_mssd_recall;  ///< mean MSSD recall over 0.05..0.5 of the diameter (BOP's AR_MSSD)
  Summary3 mssd;         ///< metres, over the posed present parts
  /// MSPD, scored when the evaluation had a camera: pixels, its thresholds 5r..50r px (r = image
  /// width / 640), the recall at each over the present parts, and their mean (BOP's AR_MSPD).
  bool mspd_scored = false;
  Summary3 mspd;                        ///< over the parts with a finite MSPD
  std::vector<double> mspd_thresholds;  ///< pixels
  std::vector<Rate> mspd_recall;
  Rate bop_mspd_recall;
  /// VSD, scored when the evaluation had the frame's depth and the part's mesh (BOP19: delta
  /// 15 mm, tau 0.05..0.5 of the diameter, correct below each threshold theta 0.05..0.5):
  /// `vsd_recall[i]` is the recall at theta i averaged over the taus, their mean BOP's AR_VSD,
  /// and `vsd` the per-part mean of the errors over the taus.
  bool vsd_scored = false;
  double vsd_delta = 0;                          ///< metres
  std::vector<double> vsd_taus, vsd_thresholds;  ///< fractions of the diameter; errors
  std::vector<Rate> vsd_recall;
  Rate bop_vsd_recall;
  Summary3 vsd;  ///< over the posed present parts
  /// How far off the tray's pose relative to the camera was found (when the poses hold one and
  /// the truth holds the true poses): the tray origin's distance, metres, and the angle, radians.
  bool tray_scored = false;
  double tray_position_error = 0, tray_rotation_error = 0;
};

/// What VSD needs besides the camera: the frame's depth (CV_16UC1 of the camera's size, in
/// units of its depth_scale, 0 where there is none) and the part's surface in the part frame.
struct VsdFrame {
  const cv::Mat* depth = nullptr;
  const TriangleMesh* mesh = nullptr;
};

/// `model`: the part's model cloud in the part frame (a mesh's or a cylinder's). Every part of
/// `truth` counts as present; one the poses do not list is missed. `camera`: the frame's camera
/// (its intrinsics, and its true pose in the world: the truth's X_WC where the truth has one);
/// MSPD projects both poses through it, and is not scored without it; a part whose frame origin
/// lies, in either pose, less than the model's radius about it (the largest distance of a model
/// point from the origin) in front of the camera's plane, where a point may be behind the
/// camera, has no MSPD (infinite: above every threshold, null in the JSON). `vsd_frame`, with the
/// camera: VSD as well (io/vsd.h); a depth image of another size than the camera's is refused
/// (InputError). Throws InputError when the poses or the truth list a hole twice.
Evaluation Evaluate(const PosesFile& poses, const perception::GroundTruth& truth,
                    const perception::ModelCloud& model,
                    const perception::CameraInfo* camera = nullptr,
                    const VsdFrame* vsd_frame = nullptr);

/// The camera MSPD projects through: `frame`'s intrinsics, and the truth's camera pose where the
/// truth has one (the frame's calibrated pose otherwise).
perception::CameraInfo ScoringCamera(const perception::CameraInfo& frame,
                                     const perception::GroundTruth& truth);

nlohmann::json EvaluationToJson(const Evaluation& e);

/// A few lines for a terminal.
std::string EvaluationSummary(const Evaluation& e);

}  // namespace traytwin::io

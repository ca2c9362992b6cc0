#pragma once
/// The perception pipeline on one RGB-D frame of a tray: 2D detection, 3D crops from virtual
/// and detected boxes, region growing, the coarse pose from the axis and plane fits, ICP
/// against the part's model cloud, and the grasp. One result per hole, each with a status and
/// a reason; a pose is only given when the status is ok, and never holds NaN.

#include <Eigen/Geometry>
#include <array>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/mesh.h"
#include "perception/cell_thresholds.h"
#include "perception/detector.h"
#include "perception/frame.h"
#include "perception/grasp.h"
#include "perception/icp.h"
#include "perception/options.h"
#include "perception/segmentation.h"
#include "perception/tray_localisation.h"
#include "perception/tray_prior.h"

namespace traytwin::perception {

enum class PartStatus {
  kOk,
  kNotFound,      ///< nothing stands in the hole
  kTooFewPoints,  ///< something stands there, with too few depth points to fit
  kRansacFailed,
  kIcpDiverged,
  kFitTooPoor,
  kDoesNotFit,  ///< the part's section does not fit the open gripper
  kOutOfReach,
  kTrayNotFound,  ///< the frame does not show the tray well enough to find it (every hole)
  kNoClearGrasp,  ///< every closing direction that fits the part brings a pad onto a neighbour
};

const char* StatusName(PartStatus status);

enum class PosedBy { kDepth, kDepthAndOutline, kOutline };
const char* PosedByName(PosedBy p);

struct PartResult {
  std::array<int, 2> hole{};
  bool found = false;     ///< a part stands in the hole (whatever the status)
  bool detected = false;  ///< a 2D detection was associated with the hole
  PartStatus status = PartStatus::kNotFound;
  std::string reason;
  int points = 0;  ///< in the segment
  // valid when status == kOk
  Eigen::Isometry3d X_WP = Eigen::Isometry3d::Identity();
  Eigen::Vector3d axis_W = Eigen::Vector3d::UnitZ();
  Grasp grasp;
  double tilt = 0;  ///< radians from the tray normal
  /// How uncertain the pose is (from the fit's normal equations) and what that means at the
  /// grasp point; the jaws' clearance used (the option's, or three standard deviations along
  /// the closing direction and the pads' landing tolerance).
  PoseCovariance covariance = PoseCovariance::Zero();
  /// The depth error the part's samples were found to share along their lines of sight
  /// (IcpResult::ray_shift; 0 where the sensor's noise is independent per pixel).
  double ray_shift = 0;
  GraspUncertainty uncertainty;
  double grasp_clearance = 0;
  /// Of the chosen grasp: how far its pads, swept down to it, pass from the nearest neighbour
  /// (INFINITY: none within 10 mm beyond what the most uncertain one would need) and what that
  /// neighbour needed (three standard deviations of both poses and the pads' landing tolerance);
  /// how many closing directions were tried and how many of them fit the part and keep clear.
  double neighbour_clearance = INFINITY;
  double neighbour_clearance_needed = 0;
  int grasp_candidates = 0;
  int clear_grasps = 0;
  /// What posed the part: its depth samples (ICP), those and its outline in the image, or the
  /// outline alone (a part the image shows where the depth has too few samples of it).
  PosedBy posed_by = PosedBy::kDepth;
  /// RMS distance between the predicted and the detected outline, pixels (0: not refined).
  double outline_rms_px = 0;
  // of the fit (also set when it was too poor)
  double rmse = 0;
  double inlier_fraction = 0;
  int icp_iterations = 0;
  std::string icp_stop;
  /// The thresholds in force at this hole.
  HoleThresholds thresholds;
};

struct FrameResult {
  std::vector<PartResult> parts;  ///< one per hole, row-major
  std::vector<Detection> detections;
  std::vector<int> detection_hole;  ///< hole index of each detection, -1 if none
  /// The sensor's noise perception assumed, and the thresholds at the tray's centre.
  DepthNoise sensor;
  HoleThresholds thresholds;
  /// The tray found in the frame (`localised`), the calibration trusted for the world, and
  /// the camera and tray poses perception used: with the tray as reference the camera's pose
  /// corrected, with the camera the tray moved to where the frame shows it.
  bool localised = false;
  TrayLocalisation tray_found;
  TrayReference reference = TrayReference::kTray;
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_WT = Eigen::Isometry3d::Identity();
  /// Milliseconds: detection, segmentation (points, boxes, crops, region growing), coarse,
  /// icp, silhouette (the outline refinement), grasp, and total (the whole frame, file loading
  /// excluded).
  std::map<std::string, double> timing_ms;
  /// How far from a grasp axis the grasp search looked for obstacles, the most over the parts
  /// (ObstacleReach; 0 when no part was posed).
  double obstacle_reach = 0;
};

/// What the caller's robot says about a grasp: empty if it can reach it, else why not.
using ReachCheck = std::function<std::string(const Eigen::Vector3d& grasp_W, double yaw)>;

/// What an earlier frame of the same cell settles for a later one, when a cell looks again
/// between picks: the tray as that frame found it (not searched for again; the camera and the
/// tray have not moved), and the holes to perceive (empty: every hole). The others are left
/// `not found` with the reason "not perceived in this frame".
struct FrameScope {
  std::optional<TrayLocalisation> tray;
  std::vector<char> holes;
};

struct PartModel {
  PartDims shape;
  std::optional<TriangleMesh> mesh;  ///< in the part frame; the model cloud samples it if set
};

class Pipeline {
 public:
  /// Samples the model cloud and builds its search tree once, for every frame.
  /// The sensor's noise is the options' `sensor:` values, the D415's where they are auto (a
  /// caller that knows the camera fills them in first), with each frame's depth unit.
  Pipeline(PerceptionOptions options, PartModel part, GripperShape gripper, uint64_t seed = 1);

  FrameResult Run(const Frame& frame, const TrayPrior& tray, const Detector& detector,
                  const ReachCheck& reach = {}, const FrameScope& scope = {}) const;

  /// The stages before the fits, for tools that fit the segments their own way.
  struct Segmentation {
    std::vector<HoleSegment> holes;   ///< one per hole
    std::vector<int> detection_hole;  ///< hole index of each detection, -1 if none
    CellModel cell;                   ///< what the thresholds were derived from (max_lean: the
                                      ///< largest lean the tray's holes allow)
    std::vector<HoleThresholds> thresholds;  ///< one per hole
    HoleThresholds centre;                   ///< at the tray's centre
  };
  /// `tray_plane_sigma`: how well the tray's top is known (its localisation's spread).
  Segmentation Segment(const Frame& frame, const TrayPrior& tray,
                       const std::vector<Detection>& detections, double tray_plane_sigma = 0) const;

  const PerceptionOptions& options() const { return options_; }
  const PartModel& part() const { return part_; }
  const ModelIndex& model() const { return *model_; }

 private:
  struct StageTimes {
    double coarse = 0, icp = 0, silhouette = 0, grasp = 0;  // milliseconds
  };
  PartResult FitHole(size_t h, const HoleSegment& seg, const Frame& frame, const TrayPrior& tray,
                     const std::vector<Detection>& detections, const CellModel& cell,
                     const HoleThresholds& thresholds, const TrayLocalisation* world_from_tray,
                     StageTimes* times) const;
  struct HoleModel;
  PartResult FitOutlineOnly(size_t h, const HoleSegment& seg, const Frame& frame,
                            const TrayPrior& tray, const std::vector<Detection>& detections,
                            const CellModel& cell, const HoleThresholds& thresholds,
                            const TrayLocalisation* world_from_tray, StageTimes* times,
                            PartResult rejected,
                            const std::vector<Eigen::Vector3d>& points_W) const;
  std::optional<PartResult> RefuseBeforeFit(size_t h, const HoleSegment& seg, const Frame& frame,
                                            const TrayPrior& tray,
                                            const std::vector<Detection>& detections,
                                            const CellModel& cell, const HoleThresholds& thresholds,
                                            const TrayLocalisation* world_from_tray,
                                            StageTimes* times, PartResult* out) const;
  PartResult ConcludeFit(size_t h, const HoleSegment& seg, const Frame& frame,
                         const TrayPrior& tray, const std::vector<Detection>& detections,
                         const CellModel& cell, const HoleThresholds& thresholds,
                         const TrayLocalisation* world_from_tray, const HoleModel& hm,
                         const IcpResult& best, StageTimes* times, PartResult res) const;
  double RmseBound(const HoleThresholds& thresholds, const HoleModel& hm,
                   const Eigen::Isometry3d& X, const std::vector<Eigen::Vector3d>& points_W) const;
  bool RefineByOutline(size_t h, const HoleSegment& seg, const Frame& frame, const TrayPrior& tray,
                       const std::vector<Detection>& detections, const HoleModel& hm,
                       const std::vector<Eigen::Vector3d>& points_W, Eigen::Isometry3d* X,
                       PartResult* res) const;
  bool Accept(const TrayPrior& tray, const CellModel& cell, const HoleThresholds& thresholds,
              const HoleModel& hm, const Eigen::Isometry3d& X,
              const TrayLocalisation* world_from_tray, bool no_correspondences,
              const std::string& too_poor, PartResult* res) const;
  /// The grasp of every posed part, against the other parts as the frame shows them. Returns
  /// how far from a grasp axis the search looked for obstacles, the most over the parts (0:
  /// none posed).
  double ChooseGrasps(const Segmentation& seg, const Frame& frame, const TrayPrior& tray,
                      const ReachCheck& reach, std::vector<PartResult>* parts) const;

  PerceptionOptions options_;
  PartModel part_;
  GripperShape gripper_;
  uint64_t seed_;
  std::unique_ptr<ModelIndex> model_;
  double model_spacing_ = 0;  ///< mean distance between neighbouring model points
};

/// The detector the options name: classical, onnx, or the oracle on the frame's ground truth
/// (`truth` must then be given).
std::unique_ptr<Detector> MakeDetector(const DetectorOptions& options, const PartDims& part,
                                       const TrayPrior& tray, const GroundTruth* truth,
                                       uint64_t seed);

}  // namespace traytwin::perception

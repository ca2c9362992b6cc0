#pragma once
/// Perception and its scoring on one frame as `traytwin perceive` and `traytwin eval` do them,
/// for the command line and the Python module alike.

#include <string>

#include "common/mesh.h"
#include "common/part_dims.h"
#include "perception/frame.h"
#include "perception/ground_truth.h"
#include "perception/model_cloud.h"
#include "perception/pipeline.h"
#include "perception/tray_prior.h"
#include "sim/scene.h"

namespace traytwin::apps {

/// What perception made of a frame, and what poses.json records beside it.
struct ScenePerception {
  perception::FrameResult result;
  std::string detector;   ///< the detector's name
  PartDims part;          ///< of the part model perception fitted
  std::string mesh_path;  ///< empty for a cylinder
};

/// The pipeline on `frame` with the scene's perception options, part, gripper, arm (the reach
/// check) and seed. `truth` is needed by the oracle detector only (with the frame's mask);
/// `frame_name` names the frame in the messages. Throws InputError when the oracle detector
/// lacks them.
ScenePerception PerceiveWithScene(const sim::Scene& scene, const perception::Frame& frame,
                                  const perception::TrayPrior& tray,
                                  const perception::GroundTruth* truth,
                                  const std::string& frame_name);

/// The model cloud `traytwin eval` scores poses with: the mesh as perception used it (centred on
/// its bounding box, like the simulator's), or the cylinder `part` when `mesh_path` is empty.
perception::ModelCloud EvaluationModel(const PartDims& part, const std::string& mesh_path);

/// The surface VSD renders: the same mesh, or the cylinder `part` with 96 sides (its flats lie
/// within 3 um of the circle of a 5 mm radius).
TriangleMesh EvaluationMesh(const PartDims& part, const std::string& mesh_path);

}  // namespace traytwin::apps

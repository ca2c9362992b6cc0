#include "apps/frame_tasks.h"

#include "common/errors.h"
#include "control/scara_model.h"
#include "sim/part_geometry.h"

namespace traytwin::apps {

ScenePerception PerceiveWithScene(const sim::Scene& scene, const perception::Frame& frame,
                                  const perception::TrayPrior& tray,
                                  const perception::GroundTruth* truth,
                                  const std::string& frame_name) {
  const perception::PerceptionOptions options = sim::PerceptionOptionsOf(scene);
  if (options.detector.kind == perception::DetectorKind::kOracle) {
    if (!truth) throw InputError(frame_name, 0, "", "the oracle detector needs its ground truth");
    if (frame.mask.empty()) throw InputError(frame_name, 0, "mask", "the oracle detector needs it");
  }
  const sim::PartGeometry geometry = sim::ResolvePartGeometry(scene.part, scene.base_dir);
  perception::PartModel part;
  part.shape = {geometry.dims.radius, geometry.dims.length};
  part.mesh = geometry.mesh;
  const GripperShape gripper = sim::GripperShapeOf(scene);
  const auto seed = static_cast<uint64_t>(scene.seed);
  const perception::Pipeline pipeline(options, part, gripper, seed);
  const auto detector = perception::MakeDetector(options.detector, part.shape, tray, truth, seed);
  const control::ScaraModel scara = sim::ScaraModelOf(scene);
  const perception::ReachCheck reach = [&](const Eigen::Vector3d& grasp_W, double yaw) {
    return control::GraspReachProblem(scara, grasp_W, yaw, scene.gripper.pad_height);
  };
  ScenePerception out;
  out.result = pipeline.Run(frame, tray, *detector, reach);
  out.detector = detector->name();
  out.part = part.shape;
  out.mesh_path = geometry.mesh_path;
  return out;
}

namespace {

// The mesh as perception used it: centred on its bounding box, like the simulator's.
TriangleMesh CentredMesh(const std::string& mesh_path) {
  sim::PartConfig config;
  config.shape = sim::PartKind::kMesh;
  config.mesh = mesh_path;
  return *sim::ResolvePartGeometry(config, "").mesh;
}

}  // namespace

perception::ModelCloud EvaluationModel(const PartDims& part, const std::string& mesh_path) {
  if (mesh_path.empty()) return perception::SampleCylinder(part.radius, part.length, 2000, 1);
  return perception::SampleMesh(CentredMesh(mesh_path), 2000, 1);
}

TriangleMesh EvaluationMesh(const PartDims& part, const std::string& mesh_path) {
  return mesh_path.empty() ? CylinderMesh(part.radius, part.length, 96) : CentredMesh(mesh_path);
}

}  // namespace traytwin::apps

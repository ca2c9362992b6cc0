// traytwin.perceive and traytwin.evaluate: the perception pipeline on a frame, with poses as
// Python objects, and their score against the ground truth as `traytwin eval` gives it.

#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <optional>
#include <variant>

#include "apps/commands.h"
#include "apps/frame_tasks.h"
#include "common/errors.h"
#include "io/evaluation.h"
#include "io/ground_truth_io.h"
#include "io/poses_io.h"
#include "python/bindings.h"
#include "python/convert.h"
#include "python/perception_result.h"

namespace traytwin::python {

namespace py = pybind11;
using perception::PartResult;
using perception::PartStatus;

namespace {

// pose values are None unless the status is ok (the library's rule: valid when ok)
template <typename F>
auto IfOk(F f) {
  return [f](const PartResult& r) -> py::object {
    if (r.status != PartStatus::kOk) return py::none();
    return py::cast(f(r));
  };
}

void BindPartPose(py::module_& m) {
  py::class_<PartResult>(m, "PartPose",
                         "What perception concluded about one hole. Pose values (metres, radians, "
                         "world frame W) are None unless status is 'ok'.")
      .def_property_readonly(
          "hole", [](const PartResult& r) { return py::make_tuple(r.hole[0], r.hole[1]); })
      .def_property_readonly("status",
                             [](const PartResult& r) { return perception::StatusName(r.status); })
      .def_readonly("reason", &PartResult::reason, "Why the status is not ok ('' when it is).")
      .def_property_readonly("ok", [](const PartResult& r) { return r.status == PartStatus::kOk; })
      .def_readonly("found", &PartResult::found, "A part stands in the hole (whatever the status).")
      .def_readonly("detected", &PartResult::detected)
      .def_readonly("points", &PartResult::points, "Depth points in the part's segment.")
      .def_property_readonly(
          "X_WP", IfOk([](const PartResult& r) -> Eigen::Matrix4d { return r.X_WP.matrix(); }),
          "4x4 pose of the part (axis centre, z = axis) in the world.")
      .def_property_readonly(
          "R", IfOk([](const PartResult& r) -> Eigen::Matrix3d { return r.X_WP.linear(); }))
      .def_property_readonly(
          "t", IfOk([](const PartResult& r) -> Eigen::Vector3d { return r.X_WP.translation(); }))
      .def_property_readonly("axis_W",
                             IfOk([](const PartResult& r) -> Eigen::Vector3d { return r.axis_W; }))
      .def_property_readonly(
          "grasp_W", IfOk([](const PartResult& r) -> Eigen::Vector3d { return r.grasp.p_W; }))
      .def_property_readonly("closing_W", IfOk([](const PartResult& r) -> Eigen::Vector3d {
                               return r.grasp.closing_W;
                             }))
      .def_property_readonly("yaw", IfOk([](const PartResult& r) { return r.grasp.yaw; }),
                             "Closing direction about world z, radians.")
      .def_property_readonly("tilt", IfOk([](const PartResult& r) { return r.tilt; }),
                             "From the tray normal, radians.")
      .def_property_readonly("grasp_width", IfOk([](const PartResult& r) { return r.grasp.width; }))
      .def_readonly("rmse", &PartResult::rmse, "Of the fit, metres.")
      .def_readonly("inlier_fraction", &PartResult::inlier_fraction)
      .def("__repr__", [](const PartResult& r) {
        return "<traytwin.PartPose [" + std::to_string(r.hole[0]) + ", " +
               std::to_string(r.hole[1]) + "] " + perception::StatusName(r.status) + ">";
      });
}

void BindPerceptionResult(py::module_& m) {
  py::class_<PerceptionResult>(m, "Perception", "What perception made of one frame.")
      .def_property_readonly(
          "parts", [](const PerceptionResult& p) { return p.perceived.result.parts; },
          "One PartPose per hole, row-major.")
      .def_property_readonly("detector",
                             [](const PerceptionResult& p) { return p.perceived.detector; })
      .def_property_readonly("timing_ms",
                             [](const PerceptionResult& p) { return p.perceived.result.timing_ms; })
      .def_property_readonly(
          "tray_found",
          [](const PerceptionResult& p) {
            const auto& r = p.perceived.result;
            return !r.localised || r.tray_found.ok;
          },
          "False when perception looked for the tray in the frame and did not find it.")
      .def(
          "to_dict", [](const PerceptionResult& p) { return ToPython(p.Json()); },
          "The content of poses.json (`traytwin perceive`).")
      .def(
          "write",
          [](const PerceptionResult& p, const std::string& path) {
            io::WritePoses(path, p.perceived.result, p.tray, p.perceived.detector, p.perceived.part,
                           p.perceived.mesh_path);
          },
          py::arg("path"), "Writes poses.json.");
}

using PosesArg = std::variant<const PerceptionResult*, std::string>;
using TruthArg = std::variant<const perception::GroundTruth*, std::string>;

py::dict Evaluate(const PosesArg& poses_arg, const TruthArg& truth_arg,
                  const perception::TrayPrior* tray, const perception::CameraInfo* camera,
                  const perception::Frame* frame) {
  if (frame && !camera) camera = &frame->camera;
  if (poses_arg.index() == 0 && !std::get<0>(poses_arg))
    throw InputError("", 0, "poses", "give a Perception or the path of a poses.json, not None");
  if (truth_arg.index() == 0 && !std::get<0>(truth_arg))
    throw InputError("", 0, "truth", "give a GroundTruth or the path of a gt.json, not None");
  nlohmann::json j;
  {
    py::gil_scoped_release release;
    const io::PosesFile poses = poses_arg.index() == 0
                                    ? std::get<0>(poses_arg)->Poses()
                                    : io::ReadPoses(std::get<1>(poses_arg), tray);
    const perception::GroundTruth truth = truth_arg.index() == 0
                                              ? *std::get<0>(truth_arg)
                                              : io::ReadGroundTruth(std::get<1>(truth_arg), tray);
    const perception::ModelCloud model = apps::EvaluationModel(poses.part, poses.mesh_path);
    // MSPD projects through the frame's camera, placed where the truth says it was
    std::optional<perception::CameraInfo> scoring;
    if (camera) scoring = io::ScoringCamera(*camera, truth);
    // VSD: the frame's depth and the part's surface
    TriangleMesh surface;
    std::optional<io::VsdFrame> vsd;
    if (frame && !frame->depth.empty()) {
      surface = apps::EvaluationMesh(poses.part, poses.mesh_path);
      vsd = io::VsdFrame{&frame->depth, &surface};
    }
    j = io::EvaluationToJson(
        io::Evaluate(poses, truth, model, scoring ? &*scoring : nullptr, vsd ? &*vsd : nullptr));
    j["detector"] = poses.detector;
    j["timing_ms"] = poses.timing_ms;
  }
  return ToPython(j);
}

}  // namespace

PerceptionResult Perceive(sim::Scene scene, const perception::Frame& frame,
                          const perception::TrayPrior& tray, const perception::GroundTruth* truth,
                          const std::optional<std::string>& detector) {
  apps::ApplyDetector(detector, &scene.perception.detector);
  py::gil_scoped_release release;
  return {apps::PerceiveWithScene(scene, frame, tray, truth, "frame"), tray};
}

void BindPerception(py::module_& m) {
  BindPartPose(m);
  BindPerceptionResult(m);
  m.def("perceive", &Perceive, py::arg("scene"), py::arg("frame"), py::arg("tray"),
        py::arg("truth") = nullptr, py::arg("detector") = py::none(),
        "The perception pipeline on a Frame with the scene's options, part, gripper and arm, as "
        "`traytwin perceive`; `detector` overrides the scene's (classical, oracle, onnx; the "
        "oracle needs the frame's GroundTruth and mask).");
  m.def("evaluate", &Evaluate, py::arg("poses"), py::arg("truth"), py::arg("tray") = nullptr,
        py::arg("camera") = nullptr, py::arg("frame") = nullptr,
        "Scores poses (a Perception, or the path of a poses.json) against the ground truth (a "
        "GroundTruth, or the path of a gt.json) as `traytwin eval` does; the eval.json content "
        "as a dict (metres and radians unless a key says otherwise). With the frame's Camera, "
        "MSPD (pixels) as well; with the Frame itself (its camera and depth), MSPD and VSD, as "
        "`traytwin eval` gives them for a frame directory.");
}

}  // namespace traytwin::python

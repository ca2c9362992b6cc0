// traytwin.render, traytwin.run_tray and traytwin.read_campaign: the simulator's frame of a
// scene, one tray end to end, and a campaign's results.

#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <filesystem>
#include <memory>
#include <mutex>

#include "apps/campaign_records.h"
#include "apps/commands.h"
#include "apps/run_results.h"
#include "common/errors.h"
#include "common/json_reader.h"
#include "io/ground_truth_io.h"
#include "python/bindings.h"
#include "python/convert.h"
#include "python/perception_result.h"
#include "sim/capture.h"
#include "sim/cell.h"
#include "sim/gl_context.h"
#include "sim/tray_run.h"

namespace traytwin::python {

namespace py = pybind11;

namespace {

// One OpenGL context for the process (a process keeps one backend for its life), made current
// on the calling thread for each render under this lock.
std::mutex gl_mutex;

sim::GlContext& SharedGl(const std::string& gl) {
  sim::GlBackend backend;
  try {
    backend = apps::GlBackendFlag(gl);
  } catch (const InputError& e) {
    throw InputError("", 0, e.key() == "--gl" ? "gl" : e.key(), e.message());
  }
  static std::unique_ptr<sim::GlContext> context;
  if (!context) {
    context = sim::GlContext::Create(backend);
  } else if (backend != sim::GlBackend::kAuto && backend != context->backend()) {
    throw InputError("", 0, "gl",
                     std::string("this process renders with ") +
                         sim::GlBackendName(context->backend()) +
                         " already; a process keeps "
                         "one OpenGL backend for its life");
  }
  context->MakeCurrent();
  return *context;
}

struct RenderResult {
  sim::Capture capture;
  sim::SettleReport settle;
  nlohmann::json gl;
};

RenderResult Render(const sim::Scene& scene, const std::string& gl, bool with_truth) {
  py::gil_scoped_release release;
  const std::lock_guard<std::mutex> lock(gl_mutex);
  sim::GlContext& context = SharedGl(gl);
  sim::Cell cell(scene);
  RenderResult out;
  out.settle = cell.Settle();
  sim::Renderer renderer(cell.model());
  out.capture = sim::CaptureFrame(cell, renderer, &out.settle, with_truth);
  out.gl = {{"backend", sim::GlBackendName(context.backend())},
            {"context", context.description()},
            {"gl_renderer", context.Renderer()}};
  return out;
}

nlohmann::json SettleJson(const sim::SettleReport& s) {
  return {{"sim_time_s", s.sim_time},     {"wall_time_s", s.wall_time},   {"steps", s.steps},
          {"all_at_rest", s.all_at_rest}, {"all_in_hole", s.all_in_hole}, {"warnings", s.warnings}};
}

void BindCapture(py::module_& m) {
  using perception::Frame;
  py::class_<RenderResult>(m, "Capture",
                           "A rendered frame of a settled cell, with its ground truth and the "
                           "tray prior perception is given.")
      .def_property_readonly(
          "frame", [](const RenderResult& r) -> const Frame& { return r.capture.frame; },
          py::return_value_policy::reference_internal)
      .def_property_readonly(
          "truth",
          [](const RenderResult& r) -> const perception::GroundTruth& { return r.capture.truth; },
          py::return_value_policy::reference_internal)
      .def_property_readonly(
          "tray",
          [](const RenderResult& r) -> const perception::TrayPrior& { return r.capture.tray; },
          py::return_value_policy::reference_internal)
      .def_property_readonly(
          "camera",
          [](const RenderResult& r) -> const perception::CameraInfo& {
            return r.capture.frame.camera;
          },
          py::return_value_policy::reference_internal,
          "The camera as calibrated (camera.json); truth.to_dict()['X_WC'] is the true pose.")
      .def_property_readonly(
          "rgb", [](const RenderResult& r) { return ImageToArray(r.capture.frame.rgb); })
      .def_property_readonly("depth",
                             [](const RenderResult& r) {
                               const Frame& f = r.capture.frame;
                               return DepthToMetres(f.depth, f.camera.depth_scale);
                             })
      .def_property_readonly(
          "mask", [](const RenderResult& r) { return ImageToArray(r.capture.frame.mask); })
      .def_property_readonly("settle",
                             [](const RenderResult& r) { return ToPython(SettleJson(r.settle)); })
      .def_property_readonly("gl", [](const RenderResult& r) { return ToPython(r.gl); })
      .def_property_readonly("timing_ms", [](const RenderResult& r) {
        const sim::CaptureTiming& t = r.capture.timing;
        return py::dict(py::arg("rgb") = t.rgb * 1e3, py::arg("depth_mask") = t.depth_mask * 1e3,
                        py::arg("sensor") = t.sensor * 1e3, py::arg("ground_truth") = t.truth * 1e3,
                        py::arg("settle_wall") = r.settle.wall_time * 1e3);
      });
}

py::dict RunTray(const sim::Scene& scene_in, const std::string& gl, const std::string& scorer,
                 const std::optional<std::string>& detector, int max_picks) {
  sim::Scene scene = scene_in;
  apps::ApplyDetector(detector, &scene.perception.detector);
  sim::RunOptions options;
  options.scorer = sim::ParseScorer(scorer, "", 0, "scorer");
  options.record_failures = false;
  if (max_picks < -1)
    throw InputError("", 0, "max_picks", std::to_string(max_picks) + " is below -1 (every part)");
  options.max_picks = max_picks;
  nlohmann::json j;
  {
    py::gil_scoped_release release;
    const std::lock_guard<std::mutex> lock(gl_mutex);
    SharedGl(gl);
    sim::Cell cell(scene);
    sim::Renderer renderer(cell.model());
    const sim::RunReport rep = sim::RunTray(cell, renderer, options);
    j = apps::RunResultsJson(rep, scene, "", {});
  }
  return ToPython(j);
}

py::dict ReadCampaign(const std::string& dir) {
  const nlohmann::json campaign =
      ReadJsonDocument((std::filesystem::path(dir) / "campaign.json").string());
  apps::CampaignRecords records;
  const std::vector<std::string> warnings = records.ReadDirectory(dir);
  py::list configs;
  for (const auto& [config, record] : records.records()) configs.append(ToPython(record));
  return py::dict(py::arg("campaign") = ToPython(campaign), py::arg("records") = configs,
                  py::arg("warnings") = warnings, py::arg("doubled") = records.doubled());
}

}  // namespace

void BindRuns(py::module_& m) {
  BindCapture(m);
  m.def("render", &Render, py::arg("scene"), py::arg("gl") = "auto", py::arg("with_truth") = true,
        "Builds the scene's cell, settles it and renders the camera's frame, as `traytwin "
        "render`. gl: auto (TRAYTWIN_GL, then EGL, then OSMesa), egl or osmesa; a process keeps "
        "the backend of its first render.");
  m.def(
      "perceive",
      [](const sim::Scene& scene, const RenderResult& capture,
         const std::optional<std::string>& detector) {
        return Perceive(scene, capture.capture.frame, capture.capture.tray, &capture.capture.truth,
                        detector);
      },
      py::arg("scene"), py::arg("capture"), py::arg("detector") = py::none(),
      "Perception on a rendered Capture (its frame, tray and, for the oracle, truth).");
  m.def("run_tray", &RunTray, py::arg("scene"), py::arg("gl") = "auto",
        py::arg("scorer") = "physics", py::arg("detector") = py::none(), py::arg("max_picks") = -1,
        "One tray end to end as `traytwin run` (no videos): the results.json content as a dict.");
  m.def("read_campaign", &ReadCampaign, py::arg("dir"),
        "A campaign directory's campaign.json and its records (results*.jsonl, one per "
        "configuration under the rule resume and merge use), as dicts.");
}

}  // namespace traytwin::python

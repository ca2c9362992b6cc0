// Benchmarks of the simulated cell on the default scene: building the model, settling the
// tray, rendering one 1280x720 RGB-D + mask frame, one physics pick, and the whole tray end
// to end (traytwin run's job), and the 2D detectors on one frame. The OpenGL backend is the one
// TRAYTWIN_GL selects (scripts/bench.sh runs both). Every benchmark reports the process's peak
// resident memory so far as peak_rss_MB.

#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <chrono>
#include <memory>
#include <opencv2/core.hpp>

#include "io/detection_metrics.h"
#include "perception/pipeline.h"
#include "perception/tray_localisation.h"
#include "sim/capture.h"
#include "sim/cell.h"
#include "sim/depth_sensor.h"
#include "sim/gl_context.h"
#include "sim/renderer.h"
#include "sim/tray_run.h"
#include "tests/sim/pick_helpers.h"

namespace traytwin::sim {
namespace {

const Scene& DefaultScene() {
  static const Scene scene = LoadScene(std::string(TRAYTWIN_SOURCE_DIR) + "/scenes/default.yaml");
  return scene;
}

double PeakRssMb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss / 1024.0;
}

void BM_BuildCell(benchmark::State& state) {
  for (auto _ : state) {
    Cell cell(DefaultScene());
    benchmark::DoNotOptimize(cell.model());
  }
  state.counters["peak_rss_MB"] = PeakRssMb();
}
BENCHMARK(BM_BuildCell)->Unit(benchmark::kMillisecond);

// Settling the 64-part tray from its start poses (the model already built).
void BM_SettleTray(benchmark::State& state) {
  Cell cell(DefaultScene());
  double sim_time = 0;
  for (auto _ : state) {
    state.PauseTiming();
    cell.Reset();
    state.ResumeTiming();
    const SettleReport r = cell.Settle();
    if (!r.all_at_rest || !r.all_in_hole) state.SkipWithError("the tray did not settle");
    sim_time = r.sim_time;
  }
  state.counters["simulated_s"] = sim_time;
  state.counters["peak_rss_MB"] = PeakRssMb();
}
BENCHMARK(BM_SettleTray)->Unit(benchmark::kMillisecond);

// Build and settle together: what a new tray costs before the first frame.
void BM_BuildAndSettleTray(benchmark::State& state) {
  for (auto _ : state) {
    Cell cell(DefaultScene());
    benchmark::DoNotOptimize(cell.Settle().steps);
  }
  state.counters["peak_rss_MB"] = PeakRssMb();
}
BENCHMARK(BM_BuildAndSettleTray)->Unit(benchmark::kMillisecond);

// One frame: colour pass, segmentation pass (depth + mask) and the d415 sensor model.
void BM_RenderFrame(benchmark::State& state) {
  static std::unique_ptr<GlContext> gl = GlContext::Create();
  Cell cell(DefaultScene());
  cell.Settle();
  Renderer renderer(cell.model());
  CaptureFrame(cell, renderer, nullptr, false);  // compiles the shaders
  CaptureTiming sum;
  for (auto _ : state) {
    const Capture cap = CaptureFrame(cell, renderer, nullptr, false);
    sum.rgb += cap.timing.rgb;
    sum.depth_mask += cap.timing.depth_mask;
    sum.sensor += cap.timing.sensor;
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["rgb_ms"] = 1e3 * sum.rgb / n;
  state.counters["depth_mask_ms"] = 1e3 * sum.depth_mask / n;
  state.counters["sensor_ms"] = 1e3 * sum.sensor / n;
  state.counters["peak_rss_MB"] = PeakRssMb();
  state.SetLabel(std::string(GlBackendName(gl->backend())) + ", " + gl->description() + ", " +
                 gl->Renderer());
}
BENCHMARK(BM_RenderFrame)->Unit(benchmark::kMillisecond)->MinTime(2.0);

// The depth sensor model alone on the default frame: 0 the parametric d415 model, 1 the stereo
// model with its three renders (two IR imagers and the projector). For one core, run the bench
// under `taskset -c 0`.
void BM_DepthModel(benchmark::State& state) {
  static std::unique_ptr<GlContext> gl = GlContext::Create();
  // 0: d415 with its defaults, 1: stereo, 2: d415 fitted to the stereo model
  Scene scene = state.range(0) == 2
                    ? LoadScene(std::string(TRAYTWIN_SOURCE_DIR) + "/scenes/fitted_d415.yaml")
                    : DefaultScene();
  if (state.range(0) == 1) scene.camera.depth_model = DepthModel::kStereo;
  Cell cell(scene);
  cell.Settle();
  Renderer renderer(cell.model());
  CaptureFrame(cell, renderer, nullptr, false);  // compiles the shaders
  double sensor = 0, render = 0, form = 0, match = 0;
  for (auto _ : state) {
    const Capture cap = CaptureFrame(cell, renderer, nullptr, false);
    sensor += cap.timing.sensor;
    render += cap.stereo.render_s;
    form += cap.stereo.form_s;
    match += cap.stereo.match_s;
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["sensor_ms"] = 1e3 * sensor / n;
  if (state.range(0) == 1) {
    state.counters["ir_renders_ms"] = 1e3 * render / n;
    state.counters["ir_images_ms"] = 1e3 * form / n;
    state.counters["matching_ms"] = 1e3 * match / n;
  }
  state.counters["peak_rss_MB"] = PeakRssMb();
  state.SetLabel(state.range(0) == 1 ? "stereo" : state.range(0) == 2 ? "d415 fitted" : "d415");
}
BENCHMARK(BM_DepthModel)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->MinTime(3.0);

// The ground truth's extra passes (visible fraction of every part).
void BM_GroundTruth(benchmark::State& state) {
  static std::unique_ptr<GlContext> gl = GlContext::Create();
  Cell cell(DefaultScene());
  const SettleReport settle = cell.Settle();
  Renderer renderer(cell.model());
  CaptureFrame(cell, renderer, &settle, true);
  double truth = 0;
  for (auto _ : state) truth += CaptureFrame(cell, renderer, &settle, true).timing.truth;
  state.counters["truth_ms"] = 1e3 * truth / static_cast<double>(state.iterations());
  state.counters["peak_rss_MB"] = PeakRssMb();
}
BENCHMARK(BM_GroundTruth)->Unit(benchmark::kMillisecond);

// The learned detector on one 1280x720 frame, on one core (target: at most 60 ms), with the
// classical one beside it. Counters: parts found at IoU 0.5 of the visible ones.
void BM_Detect(benchmark::State& state) {
  static std::unique_ptr<GlContext> gl = GlContext::Create();
  Cell cell(DefaultScene());
  const SettleReport settle = cell.Settle();
  Renderer renderer(cell.model());
  const Capture cap = CaptureFrame(cell, renderer, &settle, true);
  perception::DetectorOptions options = DefaultScene().perception.detector;
  options.kind =
      state.range(0) ? perception::DetectorKind::kOnnx : perception::DetectorKind::kClassical;
  const auto detector = perception::MakeDetector(
      options, {cell.layout().part.radius, cell.layout().part.length}, cap.tray, &cap.truth, 1);
  const int threads = cv::getNumThreads();
  cv::setNumThreads(1);
  std::vector<perception::Detection> found = detector->Detect(cap.frame, cap.tray);  // warm-up
  for (auto _ : state) found = detector->Detect(cap.frame, cap.tray);
  cv::setNumThreads(threads);
  const std::vector<cv::Rect> truth = io::VisibleBoxes(cap.truth);
  int hits = 0;
  for (int m : io::MatchDetections(found, truth)) hits += m >= 0;
  state.counters["found"] = hits;
  state.counters["visible"] = static_cast<double>(truth.size());
  state.SetLabel(std::string(detector->name()) + ", one core");
}
BENCHMARK(BM_Detect)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->MinTime(2.0);

// The tray's pose from one 1280x720 frame of the default cell, on one core (target: at most
// 15 ms), with the camera's pose off by 3 mm and 0.5 deg and the tray's by as much. Counters:
// the found pose's error against the truth (the tray relative to the camera) and its stated
// 1-sigma.
void BM_TrayLocalisation(benchmark::State& state) {
  static std::unique_ptr<GlContext> gl = GlContext::Create();
  Scene scene = DefaultScene();
  scene.calibration.camera_position_error = scene.calibration.tray_position_error = 0.003;
  scene.calibration.camera_rotation_error = scene.calibration.tray_rotation_error =
      0.5 * M_PI / 180;
  Cell cell(scene);
  const SettleReport settle = cell.Settle();
  Renderer renderer(cell.model());
  const Capture cap = CaptureFrame(cell, renderer, &settle, true);
  const perception::DepthNoise noise = PerceivedDepthNoise(scene.camera);
  const int threads = cv::getNumThreads();
  cv::setNumThreads(1);
  perception::TrayLocalisation found = perception::LocaliseTray(cap.frame, cap.tray, noise);
  for (auto _ : state) found = perception::LocaliseTray(cap.frame, cap.tray, noise);
  cv::setNumThreads(threads);
  if (!found.ok) state.SkipWithError(found.reason.c_str());
  const Eigen::Isometry3d E = (cap.truth.X_WC.inverse() * cap.truth.X_WT).inverse() *
                              (cap.frame.camera.X_WC.inverse() * found.X_WT);
  state.counters["error_mm"] = 1e3 * E.translation().norm();
  state.counters["error_deg"] = Eigen::AngleAxisd(E.linear()).angle() * 180 / M_PI;
  state.counters["sigma_mm"] = 1e3 * found.position_sigma;
  state.counters["sigma_deg"] = found.rotation_sigma * 180 / M_PI;
  state.SetLabel("one core");
}
BENCHMARK(BM_TrayLocalisation)->Unit(benchmark::kMillisecond)->MinTime(2.0);

// One physics pick (the contact phase: descend, close, lift, hold) of a part at its true grasp,
// each from the settled tray, the parts taken in turn. One thread.
void BM_PhysicsPick(benchmark::State& state) {
  Cell cell(DefaultScene());
  cell.Settle();
  const test_picks::CellState settled(cell);
  int k = 0, picked = 0;
  double sim_time = 0;
  for (auto _ : state) {
    state.PauseTiming();
    settled.Restore(cell);
    PickSimulator picker(&cell);
    const control::PickPlan plan =
        test_picks::PlanFromPark(cell, test_picks::TrueGrasp(cell, picker, k));
    state.ResumeTiming();
    const PickOutcome out = picker.Execute(k, plan);
    picked += out.success;
    sim_time += out.simulated_time;
    k = (k + 1) % cell.num_parts();
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["picks_per_s"] = benchmark::Counter(n, benchmark::Counter::kIsRate);
  state.counters["success_rate"] = picked / n;
  state.counters["simulated_s"] = sim_time / n;
  state.counters["peak_rss_MB"] = PeakRssMb();
}
BENCHMARK(BM_PhysicsPick)->Unit(benchmark::kMillisecond)->MinTime(3.0);

// Grasp planning on a perceived frame of a tight tray (10 x 10 holes at 20 mm pitch), on one
// core (target: at most 0.3 ms a part): the 37 candidate closing directions of every posed part
// against its neighbours, at as many heights as it takes, the pipeline's "grasp" stage. Args:
// perception.grasp.yaw_candidates (0: the rule's yaw alone) and height_candidates. Counters:
// the stage per posed part, the parts posed, and the heights tried per part.
void BM_GraspSearch(benchmark::State& state) {
  static std::unique_ptr<GlContext> gl = GlContext::Create();
  Scene scene = DefaultScene();
  scene.tray.rows = scene.tray.cols = 10;
  scene.tray.pitch = 0.020;
  scene.perception.grasp.yaw_candidates = static_cast<int>(state.range(0));
  scene.perception.grasp.height_candidates = static_cast<int>(state.range(1));
  Cell cell(scene);
  const SettleReport settle = cell.Settle();
  Renderer renderer(cell.model());
  const Capture cap = CaptureFrame(cell, renderer, &settle, true);
  perception::PartModel part;
  part.shape = {cell.layout().part.radius, cell.layout().part.length};
  const perception::Pipeline pipeline(PerceptionOptionsOf(scene), part, GripperShapeOf(scene), 1);
  const auto detector =
      perception::MakeDetector(scene.perception.detector, part.shape, cap.tray, &cap.truth, 1);
  const int threads = cv::getNumThreads();
  cv::setNumThreads(1);
  double grasp_ms = 0, posed = 0, heights = 0;
  const double per_height = scene.perception.grasp.yaw_candidates + 1;
  for (auto _ : state) {
    const perception::FrameResult r = pipeline.Run(cap.frame, cap.tray, *detector);
    grasp_ms += r.timing_ms.at("grasp");
    for (const auto& p : r.parts) {
      posed += p.grasp_candidates > 0;
      heights += p.grasp_candidates / per_height;
    }
  }
  cv::setNumThreads(threads);
  const double n = static_cast<double>(state.iterations());
  state.counters["grasp_ms_per_part"] = grasp_ms / std::max(1.0, posed);
  state.counters["posed"] = posed / n;
  state.counters["heights_per_part"] = heights / std::max(1.0, posed);
  state.SetLabel("one core");
}
BENCHMARK(BM_GraspSearch)
    ->Args({36, 4})
    ->Args({36, 1})
    ->Args({0, 1})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0);

// The whole tray as traytwin run does it: build the model, settle, render, perceive, and pick
// all 64 parts one after another (arg 0: physics scorer, 1: geometric; 2: geometric, the cell
// looking again before every pick, pick.reperceive: every_pick).
void BM_FullTray(benchmark::State& state) {
  static std::unique_ptr<GlContext> gl = GlContext::Create();
  RunOptions options;
  options.scorer = state.range(0) == 0 ? Scorer::kPhysics : Scorer::kGeometric;
  options.record_failures = false;
  Scene scene = DefaultScene();
  if (state.range(0) == 2) scene.pick.reperceive = control::Reperceive::kEveryPick;
  double build = 0, settle = 0, capture = 0, perceive = 0, picks = 0, succeeded = 0, again = 0,
         frames = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    Cell cell(scene);
    Renderer renderer(cell.model());
    build += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const RunReport r = RunTray(cell, renderer, options);
    settle += r.settle_wall;
    capture += r.capture_wall;
    perceive += r.perception_wall;
    picks += r.picks_wall;
    succeeded += r.succeeded;
    again += r.reperceive_wall;
    frames += r.reperceptions;
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["build_s"] = build / n;
  state.counters["settle_s"] = settle / n;
  state.counters["render_s"] = capture / n;
  state.counters["perceive_s"] = perceive / n;
  state.counters["picks_s"] = picks / n;
  state.counters["succeeded"] = succeeded / n;
  if (frames > 0) state.counters["reperceive_ms"] = 1e3 * again / frames;
  state.counters["peak_rss_MB"] = PeakRssMb();
  state.SetLabel(std::string(ScorerName(options.scorer)) + ", " +
                 control::ReperceiveName(scene.pick.reperceive));
}
BENCHMARK(BM_FullTray)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kSecond)->MinTime(5.0);

}  // namespace
}  // namespace traytwin::sim

BENCHMARK_MAIN();

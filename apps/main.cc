// traytwin: the command-line entry point. Parses arguments and dispatches to a subcommand;
// turns errors into one message on stderr and an exit status (commands.h): 2 for bad input
// (InputError, or any command-line error), 1 for a failure (IoError, any other exception).

#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdio>
#include <exception>
#include <string>

#include "apps/commands.h"
#include "common/assets.h"
#include "common/errors.h"
#include "sim/mujoco_runtime.h"

using traytwin::apps::ExitStatus;

int main(int argc, char** argv) {
  CLI::App app{
      "traytwin: a digital twin of a vision-guided SCARA cell picking small dark parts "
      "from an 8x8 charging tray"};
  app.require_subcommand(1);
  // the version, and where this program finds its shipped files (common/assets.h): under its
  // install prefix once installed, the source tree's otherwise
  app.set_version_flag("--version", [] {
    return std::string("traytwin ") + TRAYTWIN_VERSION + "\nassets: " + traytwin::AssetsDir() +
           "\nscripts: " + traytwin::ScriptsDir();
  });

  traytwin::apps::RunArgs run;
  CLI::App* run_cmd = app.add_subcommand(
      "run",
      "The whole cell on one tray: settle, capture, perceive, pick every part; write "
      "results.json, the frame and a video of each failed pick");
  run_cmd->add_option("--scene", run.scene, "Scene YAML file")->required();
  run_cmd->add_option("--out", run.out, "Output directory (created; default out/SCENE_NAME)");
  run_cmd->add_option("--seed", run.seed, "Override the scene's seed");
  run_cmd
      ->add_option("--scorer", run.scorer,
                   "physics (simulated gripper closures) or geometric (fast)")
      ->default_val("physics");
  run_cmd->add_option("--gl", run.gl,
                      "OpenGL backend: auto, egl or osmesa (default auto, or $TRAYTWIN_GL)");
  run_cmd->add_option("--detector", run.detector,
                      "classical, oracle or onnx (overrides perception.detector.kind)");
  run_cmd->add_flag("--no-video", run.no_video, "Skip the videos of failed picks");

  auto CampaignOptions = [](CLI::App* cmd, traytwin::apps::CampaignArgs* a) {
    cmd->add_option("--out", a->out,
                    "Campaign directory (created; re-running the same command resumes)")
        ->required();
    cmd->add_option("--jobs", a->jobs, "Worker processes")->default_val(1);
    cmd->add_option("--shard", a->shard,
                    "Run only configurations i with i mod M = K (K/M; default: Slurm's "
                    "SLURM_ARRAY_TASK_ID/COUNT when set)");
    cmd->add_option("--scorer", a->scorer, "physics or geometric");
    cmd->add_option("--gl", a->gl, "OpenGL backend: auto, egl or osmesa")->default_val("auto");
  };
  traytwin::apps::StressArgs stress;
  CLI::App* stress_cmd = app.add_subcommand(
      "stress",
      "Run a scene over N configurations, each with its own seed; append each result to "
      "DIR/results.jsonl and write a report");
  stress_cmd->add_option("--scene", stress.scene, "Scene YAML file")->required();
  stress_cmd->add_option("--configs", stress.configs, "Number of configurations N")->required();
  stress_cmd->add_option("--seed", stress.seed, "Base seed (default: the scene's)");
  CampaignOptions(stress_cmd, &stress.campaign);

  traytwin::apps::SweepArgs sweep;
  CLI::App* sweep_cmd = app.add_subcommand(
      "sweep",
      "Run a grid (or list) of scene overrides, K configurations per cell; append each result to "
      "DIR/results.jsonl and write a report");
  sweep_cmd->add_option("sweep", sweep.sweep, "Sweep YAML file")->required();
  CampaignOptions(sweep_cmd, &sweep.campaign);

  traytwin::apps::MergeArgs merge;
  CLI::App* merge_cmd = app.add_subcommand(
      "merge",
      "Join the shards of a campaign, checking that no configuration is missing or doubled");
  merge_cmd->add_option("dirs", merge.dirs, "Campaign directories holding the shards' results")
      ->required();
  merge_cmd->add_option("--out", merge.out, "Directory of the merged campaign")->required();

  traytwin::apps::ReplayArgs replay;
  CLI::App* replay_cmd = app.add_subcommand(
      "replay",
      "Run one configuration of a campaign again and compare it with its recorded result");
  replay_cmd->add_option("dir", replay.dir, "Campaign directory")->required();
  replay_cmd->add_option("config", replay.config, "Configuration index")->required();
  replay_cmd->add_option("--gl", replay.gl, "OpenGL backend: auto, egl or osmesa")
      ->default_val("auto");

  traytwin::apps::ReportArgs report;
  CLI::App* report_cmd = app.add_subcommand(
      "report",
      "Write summary.csv, parts.csv, report.md, report.html and plots for a campaign directory");
  report_cmd->add_option("dir", report.dir, "Campaign directory")->required();
  report_cmd->add_flag("--no-plots", report.no_plots, "Skip the matplotlib plots");
  report_cmd
      ->add_option("--gallery", report.gallery,
                   "Configurations with failures (the worst first) run again for report.html's "
                   "frame crops and pick videos; 0: none")
      ->default_val(3);
  report_cmd->add_option("--gl", report.gl, "OpenGL backend of the re-runs: auto, egl or osmesa")
      ->default_val("auto");

  traytwin::apps::DatasetArgs dataset;
  CLI::App* dataset_cmd = app.add_subcommand(
      "dataset",
      "Render N labelled frames over seeds, lighting, tilts and camera placement; write them as "
      "Pascal VOC, COCO or BOP for training and scoring elsewhere");
  dataset_cmd->add_option("--scene", dataset.scene, "Scene YAML file")->required();
  dataset_cmd->add_option("--images", dataset.images, "Frames to render N")->required();
  dataset_cmd->add_option("--out", dataset.out, "Dataset directory (created)")->required();
  dataset_cmd->add_option("--format", dataset.format, "voc, coco or bop")->default_val("coco");
  dataset_cmd
      ->add_option("--voc-split", dataset.voc_split,
                   "VOC image sets TRAIN:VAL:TEST: in each run of that many consecutive frames, "
                   "the first TRAIN train, the next VAL validate, the last TEST test")
      ->default_val("8:1:1");
  dataset_cmd
      ->add_option("--first-seed", dataset.first_seed,
                   "Seed of the first frame; frame i uses first + i")
      ->default_val(1000);
  dataset_cmd
      ->add_option("--augment", dataset.augment, "Augmented copies (rotation, colour) per frame")
      ->default_val(0);
  dataset_cmd->add_flag(
      "!--no-randomize", dataset.randomize,
      "Render the scene as it is (default: lighting, tilts, fill and camera drawn per frame)");
  dataset_cmd->add_option("--gl", dataset.gl, "OpenGL backend: auto, egl or osmesa")
      ->default_val("auto");

  traytwin::apps::DetectEvalArgs detect_eval;
  CLI::App* detect_eval_cmd = app.add_subcommand(
      "detect-eval",
      "mAP@0.5 and recall of 2D detectors on N frames rendered from seeds not used in training");
  detect_eval_cmd->add_option("--scene", detect_eval.scene, "Scene YAML file")->required();
  detect_eval_cmd->add_option("--images", detect_eval.images, "Frames to render N")->required();
  detect_eval_cmd->add_option("--detector", detect_eval.detector, "classical, oracle, onnx or all")
      ->default_val("onnx");
  detect_eval_cmd->add_option("--first-seed", detect_eval.first_seed, "Seed of the first frame")
      ->default_val(1);
  detect_eval_cmd->add_flag("--randomize", detect_eval.randomize,
                            "Draw lighting, tilts, fill and camera per frame as `dataset` does");
  detect_eval_cmd->add_option("--out", detect_eval.out, "Write the figures to this JSON file");
  detect_eval_cmd->add_option("--gl", detect_eval.gl, "OpenGL backend: auto, egl or osmesa")
      ->default_val("auto");

  traytwin::apps::RenderArgs render;
  CLI::App* render_cmd = app.add_subcommand(
      "render", "Build a scene, let the parts settle, and write one RGB-D frame with ground truth");
  render_cmd->add_option("--scene", render.scene, "Scene YAML file")->required();
  render_cmd->add_option("--out", render.out, "Output directory (created)")->required();
  render_cmd->add_option("--seed", render.seed, "Override the scene's seed");
  render_cmd->add_option("--gl", render.gl,
                         "OpenGL backend: auto, egl or osmesa (default auto, "
                         "or $TRAYTWIN_GL)");
  render_cmd->add_option("--depth-model", render.depth_model,
                         "Override camera.depth_model: ideal, d415 or stereo");
  render_cmd->add_option("--set", render.overrides,
                         "KEY=VALUE: a scene key changed for this frame, in the file's unit "
                         "(calibration.camera_position_error_mm=3); repeatable");
  render_cmd->add_flag("--strict", render.strict, "Exit with status 3 when a part does not settle");

  traytwin::apps::SensorReportArgs sensor;
  std::vector<double> sensor_distances_mm = {400,  500,  600,  700,  800,  900,  1000, 1100, 1200,
                                             1300, 1400, 1500, 1600, 1700, 1800, 1900, 2000};
  CLI::App* sensor_cmd = app.add_subcommand(
      "sensor-report",
      "Measure the d415 and stereo depth models on a flat board and on parts, beside "
      "Intel's RMS formula and fill-rate definition; write a report with a plot");
  sensor_cmd->add_option("--scene", sensor.scene, "Scene YAML: the camera, part and tray colour")
      ->required();
  sensor_cmd->add_option("--out", sensor.out, "Output directory (created)")->required();
  sensor_cmd->add_option("--seed", sensor.seed, "Override the scene's seed");
  sensor_cmd
      ->add_option("--distances-mm", sensor_distances_mm,
                   "Board distances (default 400 to 2000 by 100)")
      ->delimiter(',');
  sensor_cmd->add_option("--gl", sensor.gl, "OpenGL backend: auto, egl or osmesa")
      ->default_val("auto");
  sensor_cmd->add_option("--models", sensor.models, "Depth models to measure: d415, stereo or both")
      ->delimiter(',');
  sensor_cmd->add_option("--set", sensor.overrides,
                         "KEY=VALUE: a scene key changed for this report, in the file's unit "
                         "(camera.noise.dropout=0.05); repeatable");
  sensor_cmd->add_flag("--bench-only", sensor.bench_only,
                       "Measure the bench alone, not the cell's own frame");

  traytwin::apps::ExportMjcfArgs mjcf;
  CLI::App* mjcf_cmd = app.add_subcommand(
      "export-mjcf", "Settle the cell and write it as one MJCF file for stock MuJoCo (simulate)");
  mjcf_cmd->add_option("--scene", mjcf.scene, "Scene YAML file")->required();
  mjcf_cmd->add_option("--out", mjcf.out, "Output .xml file")->required();
  mjcf_cmd->add_option("--seed", mjcf.seed, "Override the scene's seed");

  traytwin::apps::PerceiveArgs perceive;
  CLI::App* perceive_cmd = app.add_subcommand(
      "perceive", "Find every part of a frame and estimate its pose and grasp; write poses.json");
  perceive_cmd
      ->add_option("--frame", perceive.frame,
                   "Frame directory (camera.json, rgb.png, depth.png, tray.json)")
      ->required();
  perceive_cmd
      ->add_option("--scene", perceive.scene,
                   "Scene YAML: the part, gripper, arm and perception options")
      ->required();
  perceive_cmd->add_option("--detector", perceive.detector,
                           "classical, oracle or onnx (overrides perception.detector.kind)");
  perceive_cmd->add_option("--out", perceive.out, "Output file (default FRAME/poses.json)");

  traytwin::apps::EvalArgs eval;
  CLI::App* eval_cmd = app.add_subcommand(
      "eval", "Score a poses.json against the frame's ground truth; write eval.json");
  eval_cmd->add_option("--frame", eval.frame, "Frame directory with gt.json")->required();
  eval_cmd->add_option("--poses", eval.poses, "poses.json written by perceive")->required();
  eval_cmd->add_option("--out", eval.out, "Output file (default eval.json beside the poses)");

  traytwin::apps::SceneArgs scene;
  CLI::App* scene_cmd = app.add_subcommand(
      "scene", "Check a scene and print it with every default filled in, or print the schema");
  scene_cmd->add_option("--scene", scene.scene, "Scene YAML file (omit for the defaults)");
  scene_cmd->add_flag("--schema", scene.schema, "Print the table of every key instead");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // a word where the command goes: CLI11 would only say that one is required
    if (app.get_subcommands().empty() && argc > 1 && argv[1][0] != '-') {
      std::fprintf(stderr, "traytwin: error: '%s' is not a command; traytwin --help lists them\n",
                   argv[1]);
      return ExitStatus::kBadInput;
    }
    // --help prints and succeeds; every other command-line error is bad input
    return app.exit(e) == 0 ? ExitStatus::kOk : ExitStatus::kBadInput;
  }
  // a file-size limit (ulimit -f) fails the write that passes it, reported as any I/O error,
  // rather than killing the process
  std::signal(SIGXFSZ, SIG_IGN);
  try {
    if (*run_cmd) return traytwin::apps::RunCell(run);
    if (*stress_cmd) return traytwin::apps::Stress(stress);
    if (*sweep_cmd) return traytwin::apps::Sweep(sweep);
    if (*merge_cmd) return traytwin::apps::Merge(merge);
    if (*replay_cmd) return traytwin::apps::Replay(replay);
    if (*report_cmd) return traytwin::apps::Report(report);
    if (*render_cmd) return traytwin::apps::Render(render);
    if (*dataset_cmd) return traytwin::apps::Dataset(dataset);
    if (*detect_eval_cmd) return traytwin::apps::DetectEval(detect_eval);
    if (*mjcf_cmd) return traytwin::apps::ExportMjcf(mjcf);
    if (*sensor_cmd) {
      for (double mm : sensor_distances_mm) sensor.distances_m.push_back(mm * 1e-3);
      return traytwin::apps::SensorReport(sensor);
    }
    if (*scene_cmd) return traytwin::apps::ShowScene(scene);
    if (*perceive_cmd) return traytwin::apps::Perceive(perceive);
    if (*eval_cmd) return traytwin::apps::Evaluate(eval);
  } catch (const traytwin::InputError& e) {
    std::fprintf(stderr, "traytwin: error: %s\n", e.what());
    return ExitStatus::kBadInput;
  } catch (const std::exception& e) {
    // IoError (a full disk, a permission) and every other failure
    std::fprintf(stderr, "traytwin: error: %s\n", e.what());
    return ExitStatus::kFailure;
  }
  return ExitStatus::kFailure;
}

#pragma once
/// The traytwin subcommands, each a function of its parsed arguments that returns the process
/// exit status. main.cc owns the command line; these never see CLI11.

#include <optional>
#include <string>
#include <vector>

#include "perception/options.h"
#include "sim/gl_context.h"
#include "sim/scene.h"
#include "sim/tray_run.h"

namespace traytwin::apps {

/// Exit statuses shared by every subcommand (README.md, "Exit status"): a failure is one of the
/// machine or of a run (no OpenGL, a full disk, a worker that died); bad input is anything the
/// user gave that cannot be used, the command line included.
enum ExitStatus { kOk = 0, kFailure = 1, kBadInput = 2, kNotSettled = 3 };

/// The --set KEY=VALUE items as overrides; throws InputError naming --set for an item that is
/// not KEY=VALUE.
std::vector<sim::SceneOverride> ParseSetFlags(const std::vector<std::string>& set);

/// The scene `file` with each --set KEY=VALUE applied (a scene key in the file's unit,
/// camera.noise.dropout=0.05). Throws InputError naming --set for an item that is not KEY=VALUE,
/// and naming the key for one the scene refuses.
sim::Scene LoadSceneWithSetFlags(const std::string& file, const std::vector<std::string>& set);

/// Overrides the scene's seed from --seed; throws InputError for a negative one.
void ApplySeed(const std::optional<int>& seed, sim::Scene* scene);

/// The OpenGL backend that --gl names (auto, egl or osmesa); for auto, TRAYTWIN_GL's when it is
/// set. Throws InputError naming --gl or TRAYTWIN_GL otherwise.
sim::GlBackend GlBackendFlag(const std::string& value);

/// Throws InputError naming `flag` when `path` is no place to write an output to (a FIFO, a
/// directory, ...: CheckOutputPath), so that it is refused before the work.
void CheckOutputFlag(const std::string& flag, const std::string& path);

/// Overrides the scene's detector from --detector (classical, oracle or onnx); throws
/// InputError naming the flag otherwise.
void ApplyDetector(const std::optional<std::string>& name, perception::DetectorOptions* options);

struct RenderArgs {
  std::string scene;
  std::string out;
  std::optional<int> seed;
  std::string gl = "auto";
  std::optional<std::string> depth_model;
  std::vector<std::string> overrides;  ///< --set KEY=VALUE
  bool strict = false;
};
int Render(const RenderArgs& args);

struct SensorReportArgs {
  std::string scene;
  std::string out;
  std::optional<int> seed;
  std::string gl = "auto";
  std::vector<double> distances_m;
  /// Depth model names (d415, stereo); empty for both.
  std::vector<std::string> models;
  /// KEY=VALUE scene overrides.
  std::vector<std::string> overrides;
  /// The bench alone, not the cell's own frame.
  bool bench_only = false;
};
int SensorReport(const SensorReportArgs& args);

struct ExportMjcfArgs {
  std::string scene;
  std::string out;
  std::optional<int> seed;
};
int ExportMjcf(const ExportMjcfArgs& args);

struct PerceiveArgs {
  std::string frame;
  std::string scene;
  std::optional<std::string> detector;
  std::string out;  ///< empty: FRAME/poses.json
};
int Perceive(const PerceiveArgs& args);

struct EvalArgs {
  std::string frame;
  std::string poses;
  std::string out;  ///< empty: eval.json beside the poses
};
int Evaluate(const EvalArgs& args);

struct RunArgs {
  std::string scene;
  std::string out;  ///< empty: out/<scene file name without .yaml>
  std::optional<int> seed;
  std::string scorer = "physics";
  std::string gl = "auto";
  std::optional<std::string> detector;
  bool no_video = false;
};
int RunCell(const RunArgs& args);

/// What every campaign command (stress, sweep) shares.
struct CampaignArgs {
  std::string out;
  int jobs = 1;
  std::string shard;   ///< "K/M"; empty: Slurm's array variables, or the whole campaign
  std::string scorer;  ///< empty: geometric for stress, the sweep file's for sweep
  std::string gl = "auto";
};

struct StressArgs {
  std::string scene;
  int configs = 0;
  std::optional<int> seed;
  CampaignArgs campaign;
};
int Stress(const StressArgs& args);

struct SweepArgs {
  std::string sweep;
  CampaignArgs campaign;
};
int Sweep(const SweepArgs& args);

struct MergeArgs {
  std::vector<std::string> dirs;
  std::string out;
};
int Merge(const MergeArgs& args);

struct ReplayArgs {
  std::string dir;
  int config = -1;
  std::string gl = "auto";
};
int Replay(const ReplayArgs& args);

struct ReportArgs {
  std::string dir;
  bool no_plots = false;
  int gallery = 3;  ///< configurations run again for report.html's media
  std::string gl = "auto";
};
int Report(const ReportArgs& args);

struct DatasetArgs {
  std::string scene;
  int images = 0;
  std::string out;
  std::string format = "coco";
  std::string voc_split = "8:1:1";  ///< TRAIN:VAL:TEST images per run (io::VocSplit)
  int first_seed = 1000;
  int augment = 0;  ///< augmented copies per rendered frame
  bool randomize = true;
  std::string gl = "auto";
};
int Dataset(const DatasetArgs& args);

struct DetectEvalArgs {
  std::string scene;
  int images = 0;
  std::string detector = "onnx";  ///< classical, oracle, onnx or all
  int first_seed = 1;
  bool randomize = false;
  std::string out;  ///< empty: print only
  std::string gl = "auto";
};
int DetectEval(const DetectEvalArgs& args);

struct SceneArgs {
  std::string scene;  ///< empty: the defaults
  bool schema = false;
};
int ShowScene(const SceneArgs& args);

}  // namespace traytwin::apps

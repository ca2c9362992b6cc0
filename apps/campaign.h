#pragma once
/// Campaigns: many tray runs from one description. A stress run is one scene run over N seeds;
/// a sweep is a grid of scene overrides with K seeds per cell. Configuration i has its own seed
/// derived from the base seed and i, so it can be run again alone. A sweep with a comparison
/// (`compare:` overrides) also runs every cell as a twin, the comparison's overrides applied on
/// top of the cell's, with the cell's seeds: the twin sees the same trays.
///
/// A campaign directory holds `campaign.json` (the description, every cell's scene included),
/// `scenes/cell_NNN.yaml` (to re-run a configuration with `traytwin run`), and the results: one
/// JSON line per configuration, appended and synced to disk as each finishes, in `results.jsonl`
/// or, for shard K of M, `results.K-of-M.jsonl` (campaign_records.h reads them).

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "apps/campaign_records.h"
#include "sim/gl_context.h"
#include "sim/scene.h"
#include "sim/tray_run.h"

namespace traytwin::apps {

struct CampaignCell {
  std::vector<sim::SceneOverride> overrides;  ///< empty for a stress run
  std::string scene_yaml;                     ///< the whole scene of the cell (SaveScene)
  std::string base_dir;                       ///< where the scene's relative files are found
  /// For a twin: the index of the cell it is the twin of (it runs with that cell's seeds);
  /// -1 for the campaign's own cells.
  int twin_of = -1;
};

/// A stress run (one scene, many seeds) or a sweep (a grid of scene overrides).
enum class CampaignKind { kStress, kSweep };
/// "stress" or "sweep", as campaign.json and the report write it.
const char* CampaignKindName(CampaignKind kind);

struct Campaign {
  CampaignKind kind = CampaignKind::kStress;
  std::string source;  ///< the scene or sweep file it was made from
  sim::Scorer scorer = sim::Scorer::kGeometric;
  int base_seed = 0;
  int configs_per_cell = 1;
  std::vector<std::string> swept_keys;  ///< in the order of the grid's axes
  /// The sweep's `compare:` overrides, in the file's order; empty without a comparison.
  std::vector<sim::SceneOverride> compare;
  /// The sweep's `target:`: the report gives, for each combination of the other swept keys,
  /// the smallest value of `key` from which on every cell picks at least `success` (0-1).
  struct Target {
    std::string key;
    double success = 0.99;
  };
  std::optional<Target> target;
  /// The own cells first, then their twins (if any) in the same order.
  std::vector<CampaignCell> cells;

  int size() const { return configs_per_cell * static_cast<int>(cells.size()); }
  int CellOf(int config) const { return config / configs_per_cell; }
  /// The twin of cell `cell`, or -1 when it has none.
  int TwinOf(int cell) const;
  /// The configuration whose seed `config` runs with: itself, or for a twin's configuration
  /// the one of its cell at the same place.
  int SeedConfigOf(int config) const;
  /// The seed of configuration `config`: derived from the base seed and SeedConfigOf(config),
  /// in [0, 2^31) so that `traytwin run --seed` takes it.
  int SeedOf(int config) const;
  /// The scene of configuration `config`, its seed set.
  sim::Scene SceneOf(int config) const;

  nlohmann::json ToJson() const;
  static Campaign FromJson(const nlohmann::json& j, const std::string& file);
};

/// Shard K of M: the configurations with i mod M = K.
struct Shard {
  int index = 0, count = 1;
  bool Contains(int config) const { return config % count == index; }
  bool whole() const { return count == 1; }
  /// "results.jsonl", or "results.K-of-M.jsonl".
  std::string ResultsFile() const;
};

/// Parses "K/M" (0 <= K < M); throws InputError naming --shard.
Shard ParseShard(const std::string& text);
/// K and M from a Slurm job array, when SLURM_ARRAY_TASK_ID is set: K is SLURM_ARRAY_TASK_ID
/// less SLURM_ARRAY_TASK_MIN (divided by SLURM_ARRAY_TASK_STEP when set), M is
/// SLURM_ARRAY_TASK_COUNT. Throws InputError naming the variable that is not a whole number,
/// missing or out of range.
std::optional<Shard> ShardFromEnvironment();

/// Throws InputError when `record` (a valid one: ValidateRecord) is not of `campaign`: its
/// configuration out of range, or its cell not that configuration's.
void CheckRecordOf(const Campaign& campaign, const nlohmann::json& record);

/// A record set that checks each record against `campaign` (CheckRecordOf).
CampaignRecords RecordsOf(const Campaign& campaign);

/// Makes an OpenGL context of `backend` in a short-lived child process, so that this process,
/// which forks the workers, loads no GL library. Throws std::runtime_error with the reason
/// when none can be made.
void ProbeGl(sim::GlBackend backend);

struct CampaignRunOptions {
  int jobs = 1;
  Shard shard;
  sim::GlBackend gl = sim::GlBackend::kAuto;
  /// Progress on stderr: a rewritten line on a terminal, plain lines every few seconds otherwise.
  bool progress = true;
};

struct CampaignRunSummary {
  int ran = 0;      ///< configurations run now
  int retried = 0;  ///< of them, those recorded before as worker deaths or environment errors
  /// The shard's configurations whose record is a worker death or an environment error now.
  std::vector<int> unfinished;
};

/// Runs the configurations of `campaign` in `shard` that `dir`'s results file holds no final
/// record of (none, or a retryable one: CampaignRecords), `jobs` worker processes at a time,
/// appending each record, on disk, as it finishes. A worker that dies (a crash, not an
/// exception: those are recorded by the worker) has its configuration recorded as a worker
/// death, and a new worker takes over. A record that cannot be appended stops the run: the
/// workers are killed and IoError says what failed, where, and how many records are on disk.
CampaignRunSummary RunCampaign(const Campaign& campaign, const std::string& dir,
                               const CampaignRunOptions& options);

/// Writes `dir`/campaign.json and the cells' scenes, or checks that `dir` already holds the
/// same campaign (throws InputError otherwise: resuming must not mix two campaigns).
void PrepareCampaignDir(const Campaign& campaign, const std::string& dir);

/// Reads `dir`/campaign.json.
Campaign ReadCampaign(const std::string& dir);

/// One configuration run in this process: the record that goes into the results file.
nlohmann::json RunConfiguration(const Campaign& campaign, int config, sim::GlBackend gl);

/// The `traytwin run` command that reproduces configuration `config`.
std::string ReplayCommand(const Campaign& campaign, const std::string& dir, int config);

}  // namespace traytwin::apps

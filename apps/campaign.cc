#include "apps/campaign.h"

#include <cctype>
#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>

#include "common/errors.h"
#include "common/input_checks.h"
#include "common/json_io.h"
#include "common/output_file.h"
#include "common/rng.h"

namespace traytwin::apps {

namespace fs = std::filesystem;

namespace {

std::string CellFile(const std::string& dir, int cell) {
  char name[32];
  std::snprintf(name, sizeof name, "cell_%03d.yaml", cell);
  return (fs::path(dir) / "scenes" / name).string();
}

nlohmann::json PairsJson(const std::vector<sim::SceneOverride>& overrides) {
  nlohmann::json pairs = nlohmann::json::array();  // in the sweep's order
  for (const auto& o : overrides) pairs.push_back({o.key, o.value});
  return pairs;
}

std::vector<sim::SceneOverride> PairsFromJson(const nlohmann::json& pairs) {
  std::vector<sim::SceneOverride> overrides;
  for (const auto& kv : pairs) overrides.push_back({kv.at(0), kv.at(1)});
  return overrides;
}

}  // namespace

int Campaign::TwinOf(int cell) const {
  for (size_t i = 0; i < cells.size(); ++i) {
    if (cells[i].twin_of == cell) return static_cast<int>(i);
  }
  return -1;
}

int Campaign::SeedConfigOf(int config) const {
  const int twin_of = cells.at(CellOf(config)).twin_of;
  return twin_of < 0 ? config : twin_of * configs_per_cell + config % configs_per_cell;
}

int Campaign::SeedOf(int config) const {
  return static_cast<int>(DeriveSeed(static_cast<uint64_t>(base_seed),
                                     static_cast<uint64_t>(RngStream::kCampaign),
                                     static_cast<uint64_t>(SeedConfigOf(config))) &
                          0x7fffffffu);
}

sim::Scene Campaign::SceneOf(int config) const {
  const CampaignCell& cell = cells.at(CellOf(config));
  char name[64];
  std::snprintf(name, sizeof name, "campaign cell %d", CellOf(config));
  sim::Scene scene = sim::LoadSceneText(cell.scene_yaml, name, cell.base_dir);
  scene.seed = SeedOf(config);
  return scene;
}

const char* CampaignKindName(CampaignKind kind) {
  return kind == CampaignKind::kStress ? "stress" : "sweep";
}

nlohmann::json Campaign::ToJson() const {
  nlohmann::json j_cells = nlohmann::json::array();
  for (const CampaignCell& c : cells) {
    nlohmann::json j_cell = {
        {"overrides", PairsJson(c.overrides)}, {"scene", c.scene_yaml}, {"base_dir", c.base_dir}};
    if (c.twin_of >= 0) j_cell["twin_of"] = c.twin_of;
    j_cells.push_back(j_cell);
  }
  nlohmann::json j = {{"kind", CampaignKindName(kind)},
                      {"source", source},
                      {"scorer", sim::ScorerName(scorer)},
                      {"base_seed", base_seed},
                      {"configs_per_cell", configs_per_cell},
                      {"configs", size()},
                      {"swept_keys", swept_keys},
                      {"cells", j_cells}};
  // written only with a comparison: a campaign without one reads as it did before there were any
  if (!compare.empty()) j["compare"] = PairsJson(compare);
  if (target) j["target"] = {{"key", target->key}, {"success", target->success}};
  return j;
}

Campaign Campaign::FromJson(const nlohmann::json& j, const std::string& file) {
  try {
    Campaign c;
    const std::string kind = j.at("kind");
    if (kind != CampaignKindName(CampaignKind::kStress) &&
        kind != CampaignKindName(CampaignKind::kSweep)) {
      throw InputError(file, 0, "kind", "'" + Excerpt(kind) + "' is not one of: stress, sweep");
    }
    c.kind = kind == CampaignKindName(CampaignKind::kStress) ? CampaignKind::kStress
                                                             : CampaignKind::kSweep;
    c.source = j.at("source");
    c.scorer = sim::ParseScorer(j.at("scorer").get<std::string>(), file, 0, "scorer");
    c.base_seed = j.at("base_seed");
    c.configs_per_cell = j.at("configs_per_cell");
    c.swept_keys = j.at("swept_keys").get<std::vector<std::string>>();
    if (j.contains("compare")) c.compare = PairsFromJson(j["compare"]);
    if (j.contains("target")) c.target = Target{j["target"].at("key"), j["target"].at("success")};
    for (const auto& jc : j.at("cells")) {
      CampaignCell cell;
      cell.overrides = PairsFromJson(jc.at("overrides"));
      cell.scene_yaml = jc.at("scene");
      cell.base_dir = jc.at("base_dir");
      cell.twin_of = jc.value("twin_of", -1);
      if (cell.twin_of >= static_cast<int>(j.at("cells").size())) {
        throw InputError(file, 0, "twin_of", std::to_string(cell.twin_of) + " is not a cell");
      }
      c.cells.push_back(cell);
    }
    return c;
  } catch (const nlohmann::json::exception& e) {
    throw InputError(file, 0, "", std::string("not a campaign description: ") + e.what());
  }
}

std::string Shard::ResultsFile() const {
  if (whole()) return "results.jsonl";
  return "results." + std::to_string(index) + "-of-" + std::to_string(count) + ".jsonl";
}

Shard ParseShard(const std::string& text) {
  Shard s;
  char slash = 0;
  std::istringstream in(text);
  if (!(in >> s.index >> slash >> s.count) || slash != '/' || !in.eof() || s.count < 1 ||
      s.index < 0 || s.index >= s.count) {
    throw InputError("", 0, "--shard",
                     "'" + text + "' is not K/M with 0 <= K < M (for example 2/8)");
  }
  return s;
}

namespace {

// A Slurm variable as a whole number; InputError naming it otherwise.
long EnvironmentNumber(const char* name, const char* value) {
  const std::string text(value);
  char* end = nullptr;
  errno = 0;
  const long x = std::strtol(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0' || errno == ERANGE ||
      std::isspace(static_cast<unsigned char>(text[0]))) {
    throw InputError("", 0, name, "'" + text.substr(0, 40) + "' is not a whole number");
  }
  return x;
}

}  // namespace

std::optional<Shard> ShardFromEnvironment() {
  const char* id = std::getenv("SLURM_ARRAY_TASK_ID");
  if (!id) return std::nullopt;
  const char* count = std::getenv("SLURM_ARRAY_TASK_COUNT");
  if (!count) {
    throw InputError(
        "", 0, "SLURM_ARRAY_TASK_COUNT",
        "missing while SLURM_ARRAY_TASK_ID is set; give --shard K/M to say which part to run");
  }
  const long task = EnvironmentNumber("SLURM_ARRAY_TASK_ID", id);
  const char* min = std::getenv("SLURM_ARRAY_TASK_MIN");
  const char* step = std::getenv("SLURM_ARRAY_TASK_STEP");
  const long first = min ? EnvironmentNumber("SLURM_ARRAY_TASK_MIN", min) : 0;
  const long stride = step ? EnvironmentNumber("SLURM_ARRAY_TASK_STEP", step) : 1;
  const long tasks = EnvironmentNumber("SLURM_ARRAY_TASK_COUNT", count);
  if (stride < 1)
    throw InputError("", 0, "SLURM_ARRAY_TASK_STEP",
                     std::to_string(stride) + " is not a positive step");
  const long offset = task - first;
  if (tasks < 1 || tasks > INT_MAX || offset < 0 || offset % stride != 0 ||
      offset / stride >= tasks) {
    throw InputError("", 0, "SLURM_ARRAY_TASK_ID",
                     std::string(id) + " is not a task of the array (SLURM_ARRAY_TASK_MIN " +
                         std::to_string(first) + ", SLURM_ARRAY_TASK_STEP " +
                         std::to_string(stride) + ", SLURM_ARRAY_TASK_COUNT " +
                         std::to_string(tasks) + ")");
  }
  Shard s;
  s.index = static_cast<int>(offset / stride);
  s.count = static_cast<int>(tasks);
  return s;
}

void CheckRecordOf(const Campaign& c, const nlohmann::json& record) {
  const int config = record["config"].get<int>();
  if (config >= c.size()) {
    throw InputError("", 0, "config",
                     std::to_string(config) +
                         " is out of range; the campaign has configurations [0, " +
                         std::to_string(c.size() - 1) + "]");
  }
  if (record["cell"].get<int>() != c.CellOf(config)) {
    throw InputError("", 0, "cell",
                     record["cell"].dump() + " is not configuration " + std::to_string(config) +
                         "'s cell " + std::to_string(c.CellOf(config)));
  }
}

CampaignRecords RecordsOf(const Campaign& c) {
  return CampaignRecords([&c](const nlohmann::json& r) { CheckRecordOf(c, r); });
}

void PrepareCampaignDir(const Campaign& c, const std::string& dir) {
  const fs::path manifest = fs::path(dir) / "campaign.json";
  const nlohmann::json j = c.ToJson();
  if (fs::exists(manifest)) {
    const nlohmann::json old = ReadJsonFile(manifest.string());
    if (old != j) {
      throw InputError(
          manifest.string(), 0, "",
          "holds a different campaign (scene, sweep, configuration count or scorer differ); "
          "give another --out, or remove the directory to start again");
    }
  } else {
    fs::create_directories(dir);
    WriteOutputFile(manifest.string(), j.dump(1) + "\n");
  }
  fs::create_directories(fs::path(dir) / "scenes");
  for (size_t i = 0; i < c.cells.size(); ++i) {
    const std::string file = CellFile(dir, static_cast<int>(i));
    if (!fs::exists(file)) WriteOutputFile(file, c.cells[i].scene_yaml);
  }
}

Campaign ReadCampaign(const std::string& dir) {
  const std::string file = (fs::path(dir) / "campaign.json").string();
  return Campaign::FromJson(ReadJsonFile(file), file);
}

std::string ReplayCommand(const Campaign& c, const std::string& dir, int config) {
  return "traytwin run --scene " + CellFile(dir, c.CellOf(config)) + " --seed " +
         std::to_string(c.SeedOf(config)) + " --scorer " + sim::ScorerName(c.scorer) + " --out " +
         (fs::path(dir) / "replay" / ("config_" + std::to_string(config))).string();
}

}  // namespace traytwin::apps

// traytwin stress, sweep, merge, replay and report: campaigns of many tray runs.

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "apps/campaign.h"
#include "apps/commands.h"
#include "apps/report.h"
#include "common/errors.h"
#include "common/input_checks.h"
#include "common/json_io.h"
#include "common/output_file.h"
#include "common/yaml_document.h"

namespace traytwin::apps {

namespace fs = std::filesystem;

namespace {

// the report at the end of a run or merge: report.html lists the failures without re-running
// any (traytwin report DIR does, for their media)
ReportOptions EndOfRunReport() {
  ReportOptions options;
  options.gallery.rerun = 0;
  return options;
}

Shard ShardOf(const std::string& flag) {
  if (!flag.empty()) return ParseShard(flag);
  if (const auto env = ShardFromEnvironment()) return *env;
  return {};
}

// "3, 7, 12" (the first 20)
std::string ConfigList(const std::vector<int>& configs) {
  std::string list;
  for (size_t i = 0; i < configs.size() && i < 20; ++i)
    list += (i ? ", " : "") + std::to_string(configs[i]);
  return list + (configs.size() > 20 ? ", ..." : "");
}

int RunAndReport(const Campaign& c, const CampaignArgs& args) {
  // every choice is checked, and OpenGL tried, before anything is written or run
  CampaignRunOptions options;
  options.jobs = args.jobs;
  if (args.jobs < 1 || args.jobs > 256)
    throw InputError("", 0, "--jobs",
                     std::to_string(args.jobs) + " is out of range; allowed [1, 256]");
  options.shard = ShardOf(args.shard);
  options.gl = GlBackendFlag(args.gl);
  ProbeGl(options.gl);
  PrepareCampaignDir(c, args.out);
  std::fprintf(stderr, "traytwin %s: %d configurations%s into %s\n", CampaignKindName(c.kind),
               c.size(),
               options.shard.whole() ? ""
                                     : (", shard " + std::to_string(options.shard.index) + "/" +
                                        std::to_string(options.shard.count))
                                           .c_str(),
               args.out.c_str());
  const CampaignRunSummary run = RunCampaign(c, args.out, options);
  int status = kOk;
  if (options.shard.whole()) {
    status = WriteReport(args.out, EndOfRunReport());
  } else {
    std::printf("shard %d/%d done: %s/%s; join the shards with traytwin merge\n",
                options.shard.index, options.shard.count, args.out.c_str(),
                options.shard.ResultsFile().c_str());
  }
  if (!run.unfinished.empty()) {
    std::fprintf(stderr,
                 "traytwin: error: %zu configuration(s) did not finish (their worker died, or the "
                 "machine failed "
                 "them: see `error` in %s/%s): %s; run the same command again to retry them\n",
                 run.unfinished.size(), args.out.c_str(), options.shard.ResultsFile().c_str(),
                 ConfigList(run.unfinished).c_str());
    return kFailure;
  }
  return status;
}

// whether `now` holds everything `recorded` does: a record made before a key was added to the
// records is compared on the keys it has
bool Holds(const nlohmann::json& now, const nlohmann::json& recorded) {
  if (recorded.is_object()) {
    if (!now.is_object()) return false;
    for (const auto& [key, value] : recorded.items()) {
      if (!now.contains(key) || !Holds(now[key], value)) return false;
    }
    return true;
  }
  if (recorded.is_array()) {
    if (!now.is_array() || now.size() != recorded.size()) return false;
    for (size_t i = 0; i < recorded.size(); ++i) {
      if (!Holds(now[i], recorded[i])) return false;
    }
    return true;
  }
  return now == recorded;
}

std::string FlowYaml(const YAML::Node& node) {
  YAML::Emitter out;
  out << YAML::Flow << node;
  return out.c_str();
}

}  // namespace

int Stress(const StressArgs& args) {
  const sim::Scorer scorer = args.campaign.scorer.empty() ? sim::Scorer::kGeometric
                                                          : sim::ParseScorer(args.campaign.scorer);
  if (args.configs < 1 || args.configs > 10000000) {
    throw InputError("", 0, "--configs",
                     std::to_string(args.configs) + " is out of range; allowed [1, 10000000]");
  }
  sim::Scene scene = sim::LoadScene(args.scene);
  ApplySeed(args.seed, &scene);
  Campaign c;
  c.kind = CampaignKind::kStress;
  c.source = args.scene;
  c.scorer = scorer;
  c.base_seed = scene.seed;
  c.configs_per_cell = args.configs;
  c.cells.push_back({{}, sim::SaveScene(scene), scene.base_dir});
  return RunAndReport(c, args.campaign);
}

Campaign LoadSweep(const std::string& file, const std::string& scorer_flag) {
  const YAML::Node root = yaml::ReadDocument(file);
  auto Line = [](const YAML::Node& n) { return n.Mark().line + 1; };
  if (!root.IsMap())
    throw InputError(file, 0, "", "a sweep is a map with base, configs_per_cell and grid or cells");
  const std::set<std::string> known{"base",  "configs_per_cell", "scorer", "seed", "grid",
                                    "cells", "compare",          "target"};
  for (const auto& kv : root) {
    const std::string key = kv.first.as<std::string>();
    if (!known.count(key)) {
      throw InputError(file, Line(kv.first), key,
                       "unknown key; allowed: base, configs_per_cell, scorer, seed, grid, cells, "
                       "compare, target");
    }
  }
  if (!root["base"]) throw InputError(file, 0, "base", "missing: the scene the sweep starts from");
  const std::string base =
      (fs::path(file).parent_path() / root["base"].as<std::string>()).lexically_normal().string();
  Campaign c;
  c.kind = CampaignKind::kSweep;
  c.source = file;
  if (!scorer_flag.empty()) {
    c.scorer = sim::ParseScorer(scorer_flag);
  } else if (const YAML::Node s = root["scorer"]) {
    c.scorer =
        sim::ParseScorer(s.IsScalar() ? s.Scalar() : "(not a name)", file, Line(s), "scorer");
  }
  c.configs_per_cell = root["configs_per_cell"] ? root["configs_per_cell"].as<int>() : 10;
  if (c.configs_per_cell < 1 || c.configs_per_cell > 1000000) {
    throw InputError(file, Line(root["configs_per_cell"]), "configs_per_cell",
                     std::to_string(c.configs_per_cell) + " is out of range; allowed [1, 1000000]");
  }
  std::vector<std::vector<sim::SceneOverride>> cells;
  std::vector<int> lines;
  if (root["grid"] && root["cells"])
    throw InputError(file, Line(root["cells"]), "cells", "give either grid or cells");
  if (root["grid"]) {
    const YAML::Node grid = root["grid"];
    if (!grid.IsMap() || grid.size() == 0)
      throw InputError(file, Line(grid), "grid", "a map of scene key to a list of values");
    cells.push_back({});
    for (const auto& kv : grid) {
      const std::string key = kv.first.as<std::string>();
      if (!kv.second.IsSequence() || kv.second.size() == 0) {
        throw InputError(file, Line(kv.second), "grid." + key, "a list of values");
      }
      c.swept_keys.push_back(key);
      std::vector<std::vector<sim::SceneOverride>> next;
      for (const auto& prefix : cells) {
        for (const auto& v : kv.second) {
          auto cell = prefix;
          cell.push_back({key, FlowYaml(v)});
          next.push_back(cell);
        }
      }
      cells = next;
    }
    lines.assign(cells.size(), Line(grid));
  } else if (root["cells"]) {
    for (const auto& entry : root["cells"]) {
      if (!entry.IsMap())
        throw InputError(file, Line(entry), "cells", "each cell is a map of scene key to value");
      std::vector<sim::SceneOverride> cell;
      for (const auto& kv : entry) {
        const std::string key = kv.first.as<std::string>();
        cell.push_back({key, FlowYaml(kv.second)});
        if (std::find(c.swept_keys.begin(), c.swept_keys.end(), key) == c.swept_keys.end())
          c.swept_keys.push_back(key);
      }
      cells.push_back(cell);
      lines.push_back(Line(entry));
    }
  } else {
    throw InputError(file, 0, "grid", "missing: give a grid (key: [values]) or a list of cells");
  }
  // the target: which swept key's smallest value reaching which success rate the report gives
  if (const YAML::Node target = root["target"]) {
    const char* form = "a map {key: a swept scene key, success_percent: 0-100}";
    if (!target.IsMap() || !target["key"] || !target["key"].IsScalar())
      throw InputError(file, Line(target), "target", form);
    for (const auto& kv : target) {
      const std::string k = kv.first.as<std::string>();
      if (k != "key" && k != "success_percent") {
        throw InputError(file, Line(kv.first), "target." + k, std::string("unknown key; ") + form);
      }
    }
    Campaign::Target t;
    t.key = target["key"].as<std::string>();
    if (std::find(c.swept_keys.begin(), c.swept_keys.end(), t.key) == c.swept_keys.end()) {
      throw InputError(file, Line(target["key"]), "target.key",
                       "'" + Excerpt(t.key) + "' is not one of the swept keys");
    }
    if (const YAML::Node pct = target["success_percent"]) {
      double v = NAN;
      try {
        v = pct.as<double>();
      } catch (const YAML::Exception&) {
      }
      if (!(v > 0 && v <= 100)) {
        throw InputError(file, Line(pct), "target.success_percent",
                         "'" + Excerpt(FlowYaml(pct)) + "' is out of range; allowed (0, 100]");
      }
      t.success = v / 100;
    }
    c.target = t;
  }
  // the comparison: overrides applied on top of every cell's, each key's line kept for errors
  std::map<std::string, int> compare_lines;
  if (const YAML::Node compare = root["compare"]) {
    if (!compare.IsMap() || compare.size() == 0) {
      throw InputError(file, Line(compare), "compare",
                       "a map of scene key to value, applied on top of every cell's (e.g. "
                       "{camera.depth_model: ideal})");
    }
    for (const auto& kv : compare) {
      const std::string key = kv.first.as<std::string>();
      c.compare.push_back({key, FlowYaml(kv.second)});
      compare_lines[key] = Line(kv.first);
    }
  }
  // every cell and twin is loaded and checked before anything runs
  const std::vector<std::string> keys = sim::SceneKeys();
  auto AddCell = [&](const std::string& name, const std::vector<sim::SceneOverride>& overrides,
                     int line, int twin_of) {
    // a key the comparison set is found on its own line
    auto LineOf = [&](const std::string& key) {
      const auto it = compare_lines.find(key);
      return it == compare_lines.end() ? line : it->second;
    };
    std::string what = name + " (";
    for (size_t k = 0; k < overrides.size(); ++k)
      what += (k ? ", " : "") + overrides[k].key + " = " + overrides[k].value;
    what += ")";
    for (const auto& o : overrides) {
      if (std::find(keys.begin(), keys.end(), o.key) == keys.end()) {
        throw InputError(file, LineOf(o.key), o.key,
                         "is not a scene key (traytwin scene --schema lists them)");
      }
    }
    sim::Scene scene;
    try {
      scene = sim::LoadSceneWithOverrides(base, overrides, base + " with " + what);
    } catch (const InputError& e) {
      // the line numbers of the merged scene mean nothing to the user: the key and message do
      throw InputError(file, LineOf(e.key()), "",
                       what + ": " + (e.key().empty() ? "" : e.key() + ": ") + e.message());
    }
    if (c.cells.empty()) c.base_seed = root["seed"] ? root["seed"].as<int>() : scene.seed;
    c.cells.push_back({overrides, sim::SaveScene(scene), scene.base_dir, twin_of});
  };
  for (size_t i = 0; i < cells.size(); ++i)
    AddCell("cell " + std::to_string(i), cells[i], lines[i], -1);
  if (!c.compare.empty()) {
    for (size_t i = 0; i < cells.size(); ++i) {
      std::vector<sim::SceneOverride> twin = cells[i];
      for (const sim::SceneOverride& o : c.compare) {
        const auto same =
            std::find_if(twin.begin(), twin.end(), [&o](const auto& t) { return t.key == o.key; });
        if (same == twin.end()) {
          twin.push_back(o);
        } else {
          same->value = o.value;
        }
      }
      AddCell("cell " + std::to_string(i) + "'s twin", twin, lines[i], static_cast<int>(i));
    }
  }
  return c;
}

int Sweep(const SweepArgs& args) {
  const Campaign c = LoadSweep(args.sweep, args.campaign.scorer);
  return RunAndReport(c, args.campaign);
}

int Merge(const MergeArgs& args) {
  if (args.dirs.empty()) throw InputError("", 0, "DIR", "give the directories of the shards");
  for (const std::string& dir : args.dirs) {
    std::error_code ec;
    if (fs::equivalent(args.out, dir, ec)) {
      throw InputError(
          "", 0, "--out",
          args.out + " is one of the directories merged (" + dir +
              "): the merged results would mix with the shard's; give a new directory");
    }
  }
  const Campaign c = ReadCampaign(args.dirs.front());
  CampaignRecords records = RecordsOf(c);
  for (const std::string& dir : args.dirs) {
    if (ReadCampaign(dir).ToJson() != c.ToJson()) {
      throw InputError((fs::path(dir) / "campaign.json").string(), 0, "",
                       "is another campaign than " + args.dirs.front() + "'s");
    }
    for (const std::string& w : records.ReadDirectory(dir))
      std::fprintf(stderr, "traytwin: warning: %s\n", w.c_str());
  }
  std::vector<int> missing;
  for (int i = 0; i < c.size(); ++i) {
    if (!records.records().count(i)) missing.push_back(i);
  }
  const std::vector<std::string>& doubled = records.doubled();
  if (!doubled.empty()) {
    std::string list;
    for (size_t i = 0; i < doubled.size() && i < 10; ++i) list += (i ? "; " : "") + doubled[i];
    throw InputError("", 0, "DIR",
                     std::to_string(doubled.size()) + " configuration(s) appear twice: " + list);
  }
  if (!missing.empty()) {
    throw InputError("", 0, "DIR",
                     std::to_string(missing.size()) + " of " + std::to_string(c.size()) +
                         " configurations are missing: " + ConfigList(missing) +
                         "; run the shards that hold them again (they resume)");
  }
  const std::vector<int> unfinished = records.Retryable();
  if (!unfinished.empty()) {
    std::fprintf(
        stderr,
        "traytwin: warning: %zu configuration(s) are recorded as worker deaths or environment "
        "errors: %s; "
        "re-running their shard (or stress/sweep --out on the merged directory) retries them\n",
        unfinished.size(), ConfigList(unfinished).c_str());
  }
  PrepareCampaignDir(c, args.out);
  std::string text;
  for (const auto& [config, r] : records.records()) text += r.dump() + "\n";
  WriteOutputFile((fs::path(args.out) / "results.jsonl").string(), text);
  std::printf("traytwin merge: %zu configurations from %zu directories into %s/results.jsonl\n",
              records.records().size(), args.dirs.size(), args.out.c_str());
  return WriteReport(args.out, EndOfRunReport());
}

int Replay(const ReplayArgs& args) {
  const Campaign c = ReadCampaign(args.dir);
  if (args.config < 0 || args.config >= c.size()) {
    throw InputError("", 0, "CONFIG",
                     std::to_string(args.config) + " is out of range; allowed [0, " +
                         std::to_string(c.size() - 1) + "]");
  }
  const sim::GlBackend gl = GlBackendFlag(args.gl);
  CampaignRecords records = RecordsOf(c);
  for (const std::string& w : records.ReadDirectory(args.dir))
    std::fprintf(stderr, "traytwin: warning: %s\n", w.c_str());
  const int twin_of = c.cells[c.CellOf(args.config)].twin_of;
  std::printf("configuration %d: seed %d, cell %d%s\n  %s\n", args.config, c.SeedOf(args.config),
              c.CellOf(args.config),
              twin_of < 0 ? "" : (" (the twin of cell " + std::to_string(twin_of) + ")").c_str(),
              ReplayCommand(c, args.dir, args.config).c_str());
  const nlohmann::json now = RunConfiguration(c, args.config, gl);
  std::optional<nlohmann::json> recorded;
  if (records.records().count(args.config)) recorded = records.records().at(args.config);
  const auto& s = now.at("summary");
  std::printf("  now: %d of %d picked\n", s["succeeded"].get<int>(), s["parts"].get<int>());
  if (!recorded) {
    std::printf("  no recorded result for it in %s\n", args.dir.c_str());
    return kOk;
  }
  if (recorded->contains("error")) {
    std::printf("  recorded: error: %s\n", (*recorded)["error"].get<std::string>().c_str());
    return kOk;
  }
  const bool same = Holds(s, (*recorded)["summary"]) && Holds(now["parts"], (*recorded)["parts"]);
  std::printf("  recorded: %d of %d picked; %s\n", (*recorded)["summary"]["succeeded"].get<int>(),
              (*recorded)["summary"]["parts"].get<int>(), same ? "identical" : "DIFFERENT");
  return same ? kOk : kFailure;
}

int Report(const ReportArgs& args) {
  // bad input is refused before anything is written
  if (args.gallery < 0 || args.gallery > kMaxGalleryRerun)
    throw InputError("", 0, "--gallery",
                     std::to_string(args.gallery) + " is out of range; allowed [0, " +
                         std::to_string(kMaxGalleryRerun) + "]");
  ReportOptions options;
  options.plots = !args.no_plots;
  options.gallery.rerun = args.gallery;
  options.gallery.gl = GlBackendFlag(args.gl);
  return WriteReport(args.dir, options);
}

}  // namespace traytwin::apps

#include "apps/campaign.h"

#include <fcntl.h>
#include <malloc.h>
#include <poll.h>
#include <sys/file.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <climits>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>

#include "apps/run_results.h"
#include "common/errors.h"
#include "common/input_checks.h"
#include "common/json_io.h"
#include "common/output_file.h"
#include "common/rng.h"
#include "sim/cell.h"
#include "sim/gl_context.h"
#include "sim/renderer.h"
#include "sim/tray_run.h"

namespace traytwin::apps {

namespace fs = std::filesystem;

namespace {

std::string CellFile(const std::string& dir, int cell) {
  char name[32];
  std::snprintf(name, sizeof name, "cell_%03d.yaml", cell);
  return (fs::path(dir) / "scenes" / name).string();
}

nlohmann::json OverridesJson(const std::vector<sim::SceneOverride>& overrides) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& o : overrides) j[o.key] = o.value;
  return j;
}

// The record's identity: which configuration, its seed and cell.
nlohmann::json RecordHead(const Campaign& c, int config) {
  const int cell = c.CellOf(config);
  nlohmann::json head = {{"config", config},
                         {"seed", c.SeedOf(config)},
                         {"cell", cell},
                         {"overrides", OverridesJson(c.cells[cell].overrides)}};
  if (c.cells[cell].twin_of >= 0) head["twin_of"] = c.cells[cell].twin_of;
  return head;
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

// The process's resident memory in MB, once the heap's free pages are handed back to the kernel:
// what the process still holds between configurations, whatever the last one's size.
double ResidentMbBetweenConfigurations() {
  malloc_trim(0);
  long pages = 0, resident = 0;
  if (FILE* statm = std::fopen("/proc/self/statm", "r")) {
    if (std::fscanf(statm, "%ld %ld", &pages, &resident) != 2) resident = 0;
    std::fclose(statm);
  }
  return resident * (sysconf(_SC_PAGESIZE) / 1048576.0);
}

// Runs configuration `config` with the calling thread's current OpenGL context.
nlohmann::json RunWith(const Campaign& c, int config) {
  nlohmann::json record = RecordHead(c, config);
  {
    const auto start = std::chrono::steady_clock::now();
    const sim::Scene scene = c.SceneOf(config);
    sim::Cell cell(scene);
    sim::Renderer renderer(cell.model());
    const double build =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    sim::RunOptions options;
    options.scorer = c.scorer;
    options.record_failures = false;
    const sim::RunReport rep = sim::RunTray(cell, renderer, options);
    record["summary"] = SummaryJson(rep);
    record["parts"] = PartsJson(rep, true);
    record["timing"] = TimingJson(rep);
    record["timing"]["wall_time_s"]["build"] = build;
  }
  // after the configuration's cell and renderer are gone, to see a leak across a long run
  record["timing"]["rss_mb"] = ResidentMbBetweenConfigurations();
  record["timing"]["pid"] = getpid();
  return record;
}

// "worker died: signal 9 (Killed)": how the process `who` ended
std::string SignalText(int status, const std::string& who = "worker") {
  if (WIFSIGNALED(status)) {
    return who + " died: signal " + std::to_string(WTERMSIG(status)) + " (" +
           strsignal(WTERMSIG(status)) + ")";
  }
  if (WIFEXITED(status)) return who + " exited with status " + std::to_string(WEXITSTATUS(status));
  return who + " vanished";
}

nlohmann::json ErrorRecord(const Campaign& c, int config, RecordClass error_class,
                           const std::string& message) {
  nlohmann::json record = RecordHead(c, config);
  record["error"] = message;
  record["error_kind"] = ErrorKindName(error_class);
  return record;
}

// A record as one line; text that is not UTF-8 (an exception's message) is replaced, not fatal.
std::string Dump(const nlohmann::json& record) {
  return record.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

// `text` on one line and short enough for one atomic write to a pipe
std::string OneLine(std::string text) {
  std::replace(text.begin(), text.end(), '\n', ' ');
  return text.size() > 1000 ? text.substr(0, 1000) + "..." : text;
}

// Writes all of `text` to `fd`; false when the other end is gone.
bool WriteFully(int fd, const std::string& text) {
  size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    done += static_cast<size_t>(n);
  }
  return true;
}

// Configuration `config` in a worker, as a record: its result, or its error with its class.
nlohmann::json RunInWorker(const Campaign& c, int config, sim::GlBackend gl,
                           std::unique_ptr<sim::GlContext>* context) {
  try {
    if (!*context) *context = sim::GlContext::Create(gl);
  } catch (const std::exception& e) {
    return ErrorRecord(c, config, RecordClass::kEnvironmentError, e.what());
  }
  try {
    return RunWith(c, config);
  } catch (const std::bad_alloc&) {
    return ErrorRecord(c, config, RecordClass::kEnvironmentError, "out of memory (std::bad_alloc)");
  } catch (const IoError& e) {
    return ErrorRecord(c, config, RecordClass::kEnvironmentError, e.what());
  } catch (const std::exception& e) {
    return ErrorRecord(c, config, RecordClass::kConfigurationError, e.what());
  }
}

// A worker process: reads configuration indices from `in`, runs each, leaves the record in
// `work`/<i>.json and answers "<i>\n" on `out`, or "<i> <why>\n" when it could not write the
// record (the parent records that as an environment error).
[[noreturn]] void WorkerMain(const Campaign& c, const std::string& work, sim::GlBackend gl, int in,
                             int out) {
  try {
    std::unique_ptr<sim::GlContext> context;
    FILE* from_parent = fdopen(in, "r");
    char line[64];
    while (from_parent && std::fgets(line, sizeof line, from_parent)) {
      const int config = std::atoi(line);
      // fault injection for the tests: this configuration kills its worker as a crash would
      if (const char* crash = std::getenv("TRAYTWIN_CRASH_CONFIG");
          crash && std::atoi(crash) == config)
        std::abort();
      const nlohmann::json record = RunInWorker(c, config, gl, &context);
      std::string answer = std::to_string(config);
      try {
        WriteOutputFile((fs::path(work) / (std::to_string(config) + ".json")).string(),
                        Dump(record));
      } catch (const std::exception& e) {
        answer += " " + OneLine(e.what());
      }
      if (!WriteFully(out, answer + "\n")) break;
    }
    std::fflush(nullptr);
  } catch (...) {
    // nothing may leave a worker but its exit: the parent records the configuration in flight
    _exit(70);
  }
  _exit(0);
}

struct Worker {
  pid_t pid = -1;
  int to = -1, from = -1;
  int config = -1;  // in flight, or -1
  std::string buffer;
};

class Progress {
 public:
  Progress(int total, int done, bool enabled)
      : total_(total),
        done_(done),
        start_done_(done),
        enabled_(enabled),
        tty_(isatty(STDERR_FILENO)) {}
  // a configuration finished now
  void Count(const nlohmann::json& record) {
    ++done_;
    Seed(record);
  }
  void Show(bool final) {
    if (!enabled_) return;
    const auto now = std::chrono::steady_clock::now();
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    if (!tty_ && !final && std::chrono::duration<double>(now - last_).count() < 10) return;
    last_ = now;
    const double rate = elapsed > 0 ? (done_ - start_done_) / elapsed : 0;
    const double eta = rate > 0 ? (total_ - done_) / rate : 0;
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  "%d/%d configurations, %.2f/s, ETA %.0f s, success %.2f %% of %ld parts%s", done_,
                  total_, rate, eta, parts_ ? 100.0 * succeeded_ / parts_ : 0.0, parts_,
                  errors_ ? (", " + std::to_string(errors_) + " errors").c_str() : "");
    std::fprintf(stderr, tty_ ? "\r%s\033[K%s" : "%s%s", buf, tty_ && !final ? "" : "\n");
    std::fflush(stderr);
  }
  // a configuration finished earlier: it counts in the success rate, not in the rate
  void Seed(const nlohmann::json& record) {
    if (record.contains("summary")) {
      parts_ += record["summary"].value("parts", 0);
      succeeded_ += record["summary"].value("succeeded", 0);
    } else {
      ++errors_;
    }
  }

 private:
  int total_, done_, start_done_;
  bool enabled_, tty_;
  long parts_ = 0, succeeded_ = 0;
  int errors_ = 0;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now(), last_ = start_;
};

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

void ProbeGl(sim::GlBackend backend) {
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0)
    throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
  if (pid == 0) {
    close(fds[0]);
    std::string why;
    try {
      sim::GlContext::Create(backend);
    } catch (const std::exception& e) {
      why = OneLine(e.what());
    }
    WriteFully(fds[1], why);
    _exit(why.empty() ? 0 : 1);
  }
  close(fds[1]);
  std::string why;
  char buf[512];
  for (ssize_t n; (n = read(fds[0], buf, sizeof buf)) != 0;) {
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) break;
    why.append(buf, static_cast<size_t>(n));
  }
  close(fds[0]);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return;
  if (why.empty()) why = SignalText(status, "the process that tried it");
  throw std::runtime_error(std::string("OpenGL (") + sim::GlBackendName(backend) + "): " + why +
                           "; no configuration was run");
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

nlohmann::json RunConfiguration(const Campaign& c, int config, sim::GlBackend gl) {
  const auto context = sim::GlContext::Create(gl);
  return RunWith(c, config);
}

std::string ReplayCommand(const Campaign& c, const std::string& dir, int config) {
  return "traytwin run --scene " + CellFile(dir, c.CellOf(config)) + " --seed " +
         std::to_string(c.SeedOf(config)) + " --scorer " + sim::ScorerName(c.scorer) + " --out " +
         (fs::path(dir) / "replay" / ("config_" + std::to_string(config))).string();
}

CampaignRunSummary RunCampaign(const Campaign& c, const std::string& dir,
                               const CampaignRunOptions& options) {
  const std::string results = (fs::path(dir) / options.shard.ResultsFile()).string();
  // one run per results file: a second one at the same time would record configurations twice
  const std::string lock_file = results + ".lock";
  const int lock = open(lock_file.c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0644);
  if (lock < 0) throw IoError(lock_file, "cannot open the lock file", errno);
  if (flock(lock, LOCK_EX | LOCK_NB) != 0) {
    close(lock);
    throw InputError(results, 0, "",
                     "another traytwin is running these configurations now (" + lock_file +
                         " is locked); wait for it or give another --out or --shard");
  }
  // the lock is released on every way out: closing its descriptor does it
  struct Unlock {
    int fd;
    ~Unlock() { close(fd); }
  } unlock{lock};

  CampaignRecords old = RecordsOf(c);
  const std::string warning = old.Read(results, true);
  if (!warning.empty()) std::fprintf(stderr, "traytwin: warning: %s\n", warning.c_str());
  std::deque<int> pending;
  std::vector<int> retry;
  int in_shard = 0;
  for (int i = 0; i < c.size(); ++i) {
    if (!options.shard.Contains(i)) continue;
    ++in_shard;
    const auto r = old.records().find(i);
    if (r != old.records().end() && !IsRetryable(r->second)) continue;
    pending.push_back(i);
    if (r != old.records().end()) retry.push_back(i);
  }
  // a twin's configuration runs right after its cell's: a run cut short leaves pairs to compare
  std::stable_sort(pending.begin(), pending.end(),
                   [&c](int a, int b) { return c.SeedConfigOf(a) < c.SeedConfigOf(b); });
  CampaignRunSummary summary;
  summary.retried = static_cast<int>(retry.size());
  if (!retry.empty()) {
    std::string list;
    for (size_t i = 0; i < retry.size() && i < 20; ++i)
      list += (i ? ", " : "") + std::to_string(retry[i]);
    std::fprintf(stderr,
                 "traytwin %s: retrying %zu configuration(s) recorded as worker deaths or "
                 "environment errors: %s%s\n",
                 CampaignKindName(c.kind), retry.size(), list.c_str(),
                 retry.size() > 20 ? ", ..." : "");
  }
  Progress progress(in_shard, in_shard - static_cast<int>(pending.size()), options.progress);
  for (const auto& [config, r] : old.records()) {
    if (options.shard.Contains(config) && !IsRetryable(r)) progress.Seed(r);
  }
  // the records read are not needed past here, and each worker forked below would carry them
  // (some 80 kB a configuration of 64 parts as parsed JSON: hundreds of MB in a long campaign)
  old = RecordsOf(c);
  malloc_trim(0);
  if (pending.empty()) {
    progress.Show(true);
    return summary;
  }
  // the workers' records in flight; what a stopped run left there is stale
  const fs::path work = fs::path(dir) / ".work" / fs::path(options.shard.ResultsFile()).stem();
  std::error_code ec;
  fs::remove_all(work, ec);
  fs::create_directories(work);
  AppendFile log(results);
  std::signal(SIGPIPE, SIG_IGN);

  const pid_t parent = getpid();
  std::vector<Worker> workers;
  auto Spawn = [&]() {
    int down[2], up[2];
    if (pipe(down) != 0) throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
    if (pipe(up) != 0) {
      close(down[0]);
      close(down[1]);
      throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
    }
    std::fflush(nullptr);
    const pid_t pid = fork();
    if (pid < 0) throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
    if (pid == 0) {
      prctl(PR_SET_PDEATHSIG, SIGKILL);  // a killed run leaves no workers behind
      if (getppid() != parent) _exit(0);
      close(down[1]);
      close(up[0]);
      // the other workers' pipe ends: held open here, a worker would never see its end of input
      for (const Worker& other : workers) {
        if (other.to >= 0) close(other.to);
        if (other.from >= 0) close(other.from);
      }
      close(log.fd());
      close(lock);
      WorkerMain(c, work.string(), options.gl, down[0], up[1]);
    }
    close(down[0]);
    close(up[1]);
    Worker w;
    w.pid = pid;
    w.to = down[1];
    w.from = up[0];
    return w;
  };
  int on_disk = in_shard - static_cast<int>(pending.size());
  auto Append = [&](const nlohmann::json& record) {
    try {
      log.Append(Dump(record) + "\n");
    } catch (const IoError& e) {
      throw IoError(
          results,
          "cannot append the record of configuration " + record["config"].dump() + ": " +
              std::strerror(e.error_number()) + "; the run stopped with " +
              std::to_string(on_disk) + " of " + std::to_string(in_shard) +
              " configurations on disk: run the same command again to resume once that is fixed");
    }
    ++on_disk;
    progress.Count(record);
    if (IsRetryable(record)) summary.unfinished.push_back(record["config"].get<int>());
  };
  // every worker killed and reaped: what a stopped run leaves
  auto StopWorkers = [&] {
    for (Worker& w : workers) {
      if (w.pid < 0) continue;
      kill(w.pid, SIGKILL);
      while (waitpid(w.pid, nullptr, 0) < 0 && errno == EINTR) {
      }
      if (w.to >= 0) close(w.to);
      if (w.from >= 0) close(w.from);
      w = Worker();
    }
  };

  try {
    const int jobs = std::max(1, std::min<int>(options.jobs, static_cast<int>(pending.size())));
    for (int j = 0; j < jobs; ++j) workers.push_back(Spawn());
    auto Busy = [&] {
      for (const Worker& w : workers) {
        if (w.config >= 0) return true;
      }
      return false;
    };
    while (!pending.empty() || Busy()) {
      for (Worker& w : workers) {
        if (w.config >= 0 || pending.empty() || w.pid < 0) continue;
        w.config = pending.front();
        pending.pop_front();
        // a worker that is gone has its death noticed below
        WriteFully(w.to, std::to_string(w.config) + "\n");
      }
      std::vector<pollfd> fds;
      for (const Worker& w : workers) fds.push_back({w.config >= 0 ? w.from : -1, POLLIN, 0});
      poll(fds.data(), fds.size(), 1000);
      for (size_t k = 0; k < workers.size(); ++k) {
        Worker& w = workers[k];
        if (w.config < 0 || !(fds[k].revents & (POLLIN | POLLHUP | POLLERR))) continue;
        char buf[1024];
        const ssize_t n = read(w.from, buf, sizeof buf);
        if (n < 0 && errno == EINTR) continue;
        if (n > 0) {
          w.buffer.append(buf, static_cast<size_t>(n));
          const size_t nl = w.buffer.find('\n');
          if (nl == std::string::npos) continue;
          const std::string answer = w.buffer.substr(0, nl);
          w.buffer.erase(0, nl + 1);
          const size_t space = answer.find(' ');
          const int config = std::atoi(answer.substr(0, space).c_str());
          const fs::path file = work / (std::to_string(config) + ".json");
          nlohmann::json record;
          if (space != std::string::npos) {
            record =
                ErrorRecord(c, config, RecordClass::kEnvironmentError,
                            "the worker could not write its record: " + answer.substr(space + 1));
          } else {
            record = nlohmann::json::parse(std::ifstream(file), nullptr, false);
            if (record.is_discarded() || !record.is_object() ||
                record.value("config", -1) != config) {
              record = ErrorRecord(c, config, RecordClass::kEnvironmentError,
                                   "the worker's record " + file.string() + " could not be read");
            }
          }
          Append(record);
          std::error_code ec;
          fs::remove(file, ec);
          w.config = -1;
          ++summary.ran;
          continue;
        }
        // the pipe closed: the worker died with a configuration in flight
        int status = 0;
        while (waitpid(w.pid, &status, 0) < 0 && errno == EINTR) {
        }
        close(w.to);
        close(w.from);
        const int config = w.config;
        w = Worker();  // the descriptors' numbers may come back with the next pipe
        Append(ErrorRecord(c, config, RecordClass::kWorkerDeath, SignalText(status)));
        ++summary.ran;
        if (!pending.empty()) w = Spawn();
      }
      progress.Show(false);
    }
  } catch (...) {
    StopWorkers();
    throw;
  }
  for (Worker& w : workers) {
    if (w.pid < 0) continue;
    close(w.to);
    while (waitpid(w.pid, nullptr, 0) < 0 && errno == EINTR) {
    }
    close(w.from);
  }
  progress.Show(true);
  // what is retryable now: the records of this run, and none of the earlier ones is left
  std::sort(summary.unfinished.begin(), summary.unfinished.end());
  return summary;
}

}  // namespace traytwin::apps

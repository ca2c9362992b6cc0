#include "apps/campaign_worker.h"

// A configuration run in this process or in a worker process, as its record, and the probe
// that shows an OpenGL backend works before a campaign starts.

#include <fcntl.h>
#include <malloc.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>

#include "apps/run_results.h"
#include "common/errors.h"
#include "common/output_file.h"
#include "sim/cell.h"
#include "sim/gl_context.h"
#include "sim/renderer.h"
#include "sim/tray_run.h"

namespace traytwin::apps {

namespace fs = std::filesystem;

namespace {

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

// `text` on one line and short enough for one atomic write to a pipe
std::string OneLine(std::string text) {
  std::replace(text.begin(), text.end(), '\n', ' ');
  return text.size() > 1000 ? text.substr(0, 1000) + "..." : text;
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

}  // namespace

std::string SignalText(int status, const std::string& who) {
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

std::string Dump(const nlohmann::json& record) {
  return record.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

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

nlohmann::json RunConfiguration(const Campaign& c, int config, sim::GlBackend gl) {
  const auto context = sim::GlContext::Create(gl);
  return RunWith(c, config);
}

}  // namespace traytwin::apps

#include "apps/campaign.h"

// A campaign's run: the configurations still to do handed out to worker processes, their
// records appended as they finish, a worker that died replaced and its configuration recorded
// as a worker death, the progress shown.

#include <fcntl.h>
#include <malloc.h>
#include <poll.h>
#include <sys/file.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>

#include "apps/campaign_worker.h"
#include "common/errors.h"
#include "common/output_file.h"

namespace traytwin::apps {

namespace fs = std::filesystem;

namespace {

// A worker process as the run sees it: its pipes and the configuration it runs.
struct Worker {
  pid_t pid = -1;
  int to = -1, from = -1;
  int config = -1;  // in flight, or -1
  std::string buffer;
};

// The progress line on stderr: configurations done, their rate, the time left and the success
// rate so far; redrawn in place on a terminal, a line every 10 s otherwise.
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

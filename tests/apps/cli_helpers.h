#pragma once
// Running the traytwin binary from tests, as a user would.

#include <poll.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace traytwin::cli_test {

namespace fs = std::filesystem;

struct CliRun {
  int status = -1;
  std::string out, err;
};

inline std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline fs::path Scratch(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("traytwin_cli_test_" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

// Runs `traytwin <args>` from the source tree; `env` ("VAR=value ...") is set for it.
inline CliRun Traytwin(const std::string& args, const fs::path& scratch,
                       const std::string& env = "") {
  const fs::path out = scratch / "stdout.txt", err = scratch / "stderr.txt";
  const std::string cmd = std::string("cd ") + TRAYTWIN_SOURCE_DIR + " && " + env + " " +
                          TRAYTWIN_BINARY + " " + args + " > " + out.string() + " 2> " +
                          err.string();
  CliRun r;
  const int raw = std::system(cmd.c_str());
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  r.out = Slurp(out);
  r.err = Slurp(err);
  return r;
}

// Runs `traytwin <args>` from the source tree with no file it writes allowed past
// `max_file_bytes` (RLIMIT_FSIZE, as `ulimit -f`): a write that passes it fails with EFBIG, as
// on a full disk. Its stdout and stderr are pipes, which the limit does not touch.
inline CliRun TraytwinWithFileLimit(const std::string& args, rlim_t max_file_bytes) {
  int out[2], err[2];
  if (pipe(out) != 0 || pipe(err) != 0) return {};
  const pid_t pid = fork();
  if (pid == 0) {
    dup2(out[1], STDOUT_FILENO);
    dup2(err[1], STDERR_FILENO);
    for (int fd : {out[0], out[1], err[0], err[1]}) close(fd);
    const rlimit limit{max_file_bytes, max_file_bytes};
    if (chdir(TRAYTWIN_SOURCE_DIR) != 0 || setrlimit(RLIMIT_FSIZE, &limit) != 0) _exit(127);
    const std::string cmd = std::string("exec ") + TRAYTWIN_BINARY + " " + args;
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  close(out[1]);
  close(err[1]);
  CliRun r;
  // both pipes drained as they fill: one left unread could block the other's writer
  pollfd fds[2] = {{out[0], POLLIN, 0}, {err[0], POLLIN, 0}};
  std::string* text[2] = {&r.out, &r.err};
  for (int open_pipes = 2; open_pipes > 0;) {
    if (poll(fds, 2, -1) < 0) continue;
    for (int k = 0; k < 2; ++k) {
      if (fds[k].fd < 0 || !(fds[k].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      char buf[4096];
      const ssize_t n = read(fds[k].fd, buf, sizeof buf);
      if (n < 0 && errno == EINTR) continue;
      if (n > 0) {
        text[k]->append(buf, static_cast<size_t>(n));
      } else {
        close(fds[k].fd);
        fds[k].fd = -1;
        --open_pipes;
      }
    }
  }
  int raw = 0;
  waitpid(pid, &raw, 0);
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  return r;
}

}  // namespace traytwin::cli_test

#pragma once
// Running the traytwin binary from tests, as a user would.

#include <sys/wait.h>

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

// Runs `traytwin <args>` from the source tree.
inline CliRun Traytwin(const std::string& args, const fs::path& scratch) {
  const fs::path out = scratch / "stdout.txt", err = scratch / "stderr.txt";
  const std::string cmd = std::string("cd ") + TRAYTWIN_SOURCE_DIR + " && " + TRAYTWIN_BINARY + " " +
                          args + " > " + out.string() + " 2> " + err.string();
  CliRun r;
  const int raw = std::system(cmd.c_str());
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  r.out = Slurp(out);
  r.err = Slurp(err);
  return r;
}

}  // namespace traytwin::cli_test

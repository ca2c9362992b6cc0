// The exit status of every command as README.md documents it (0 done, 1 failure, 2 bad input,
// 3 a part that did not settle under render --strict),
// and outputs that name something other than a regular file: a symbolic link is written
// through and stays, a character device is written through, a FIFO or a directory is refused.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "tests/apps/cli_helpers.h"

namespace traytwin::cli_test {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

// A 3 x 3 tray: its frame, poses and a two-configuration campaign take a few seconds, made when
// a test first needs them, in a directory of this process (ctest runs the tests side by side).
class Commands : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(Scratch("exit_codes_" + std::to_string(getpid())));
    std::ofstream(*dir_ / "small.yaml") << "seed: 4\ntray:\n  rows: 3\n  cols: 3\n";
    std::ofstream(*dir_ / "sweep.yaml")
        << "base: small.yaml\nconfigs_per_cell: 1\ngrid:\n  tilt.max_deg: [5]\n";
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
  }

  static std::string In(const std::string& name) { return (*dir_ / name).string(); }
  static std::string Scene() { return In("small.yaml"); }
  static std::string Frame() { return In("frame"); }
  static std::string Poses() { return In("frame/poses.json"); }
  static std::string Campaign() { return In("campaign"); }
  // Frame() and Poses(), Campaign(): made the first time a test needs them
  static void MakeFrame() {
    if (fs::exists(Poses())) return;
    ASSERT_EQ(Traytwin("render --scene " + Scene() + " --out " + Frame(), *dir_).status, 0);
    ASSERT_EQ(Traytwin("perceive --frame " + Frame() + " --scene " + Scene(), *dir_).status, 0);
  }
  static void MakeCampaign() {
    if (fs::exists(Campaign() + "/report.md")) return;
    ASSERT_EQ(
        Traytwin("stress --scene " + Scene() + " --configs 2 --out " + Campaign(), *dir_).status,
        0);
  }

  // Each command's arguments, complete and valid, writing its output to `out`.
  static std::vector<std::string> EveryCommand(const std::string& out) {
    return {"run --scene " + Scene() + " --scorer geometric --no-video --out " + out,
            "render --scene " + Scene() + " --out " + out,
            "export-mjcf --scene " + Scene() + " --out " + out,
            "perceive --frame " + Frame() + " --scene " + Scene() + " --out " + out,
            "eval --frame " + Frame() + " --poses " + Poses() + " --out " + out,
            "dataset --scene " + Scene() + " --images 1 --out " + out,
            "detect-eval --scene " + Scene() + " --images 1 --detector classical --out " + out,
            "stress --scene " + Scene() + " --configs 1 --out " + out,
            "sweep " + In("sweep.yaml") + " --out " + out,
            "merge " + Campaign() + " --out " + out,
            "replay " + Campaign() + " 0",
            "report " + Campaign() + " --no-plots",
            "scene --scene " + Scene()};
  }

  static fs::path* dir_;
};

fs::path* Commands::dir_ = nullptr;

std::string Name(const std::string& args) { return args.substr(0, args.find(' ')); }

TEST_F(Commands, EveryCommandLineErrorIsBadInput) {
  const fs::path scratch = Scratch("exit_codes_cli");
  for (const std::string& args : EveryCommand((scratch / "out").string())) {
    const CliRun unknown = Traytwin(args + " --no-such-flag", scratch);
    EXPECT_EQ(unknown.status, 2) << args;
    EXPECT_THAT(unknown.err, HasSubstr("--no-such-flag")) << args;
    const CliRun help = Traytwin(Name(args) + " --help", scratch);
    EXPECT_EQ(help.status, 0) << args;
    EXPECT_THAT(help.out, HasSubstr("Usage")) << args;
  }
  EXPECT_FALSE(fs::exists(scratch / "out"));
  const std::vector<std::pair<std::string, std::string>> errors = {
      {"", "A subcommand is required"},
      {"frobnicate", "'frobnicate' is not a command"},
      {"render --out " + (scratch / "out").string(), "--scene is required"},
      {"merge --out " + (scratch / "out").string(), "dirs is required"},
      {"stress --scene " + Scene() + " --configs many --out " + (scratch / "out").string(),
       "--configs"},
      {"replay " + Campaign() + " first", "first"},
      {"dataset --scene " + Scene() + " --images 1 --first-seed 1.5 --out " +
           (scratch / "out").string(),
       "--first-seed"},
      {"stress --scene " + Scene() + " --configs 1 --jobs 0 --out " + (scratch / "out").string(),
       "--jobs: 0 is out of range"},
      {"stress --scene " + Scene() + " --configs 1 --shard 3/2 --out " + (scratch / "out").string(),
       "--shard"},
      {"run --scene " + Scene() + " --gl vulkan --out " + (scratch / "out").string(),
       "--gl: 'vulkan' is not one of"},
  };
  for (const auto& [args, message] : errors) {
    const CliRun r = Traytwin(args, scratch);
    EXPECT_EQ(r.status, 2) << args;
    EXPECT_THAT(r.err, HasSubstr(message)) << args;
  }
  EXPECT_FALSE(fs::exists(scratch / "out"));
}

TEST_F(Commands, AMissingInputFileIsBadInputForEveryCommand) {
  const fs::path scratch = Scratch("exit_codes_input");
  const std::string out = (scratch / "out").string();
  const std::string nosuch = (scratch / "nosuch").string();
  const std::vector<std::string> commands = {
      "run --scene " + nosuch + ".yaml --out " + out,
      "render --scene " + nosuch + ".yaml --out " + out,
      "export-mjcf --scene " + nosuch + ".yaml --out " + out,
      "perceive --frame " + nosuch + " --scene " + Scene() + " --out " + out,
      "eval --frame " + Frame() + " --poses " + nosuch + ".json --out " + out,
      "dataset --scene " + nosuch + ".yaml --images 1 --out " + out,
      "detect-eval --scene " + nosuch + ".yaml --images 1 --out " + out,
      "stress --scene " + nosuch + ".yaml --configs 1 --out " + out,
      "sweep " + nosuch + ".yaml --out " + out,
      "merge " + nosuch + " --out " + out,
      "replay " + nosuch + " 0",
      "report " + nosuch,
      "scene --scene " + nosuch + ".yaml",
  };
  for (const std::string& args : commands) {
    const CliRun r = Traytwin(args, scratch);
    EXPECT_EQ(r.status, 2) << args << "\n" << r.err;
    EXPECT_THAT(r.err, HasSubstr(nosuch)) << args;
  }
  EXPECT_FALSE(fs::exists(out));
}

// With no file allowed to grow past 0 bytes, every write fails as on a full disk: a failure
// (1), not bad input, naming the file and the system's reason; nothing half-written is left.
TEST_F(Commands, AFailedWriteIsAFailureForEveryCommandThatWrites) {
  const fs::path scratch = Scratch("exit_codes_io");
  MakeFrame();
  MakeCampaign();
  const std::string report_before = Slurp(*dir_ / "campaign/summary.csv");
  for (const std::string& args : EveryCommand((scratch / "out").string())) {
    const std::string name = Name(args);
    if (name == "replay" || name == "scene") continue;  // they write nothing
    const CliRun r = TraytwinWithFileLimit(args, 0);
    EXPECT_EQ(r.status, 1) << args << "\n" << r.err;
    EXPECT_THAT(r.err, HasSubstr("File too large")) << args;
    EXPECT_THAT(r.err, HasSubstr("traytwin: error: ")) << args;
    // no file of it, whole or part, and no temporary one
    for (const auto& e : fs::recursive_directory_iterator(scratch)) {
      EXPECT_FALSE(e.is_regular_file() && e.file_size() > 0) << args << " left " << e.path();
      EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos)
          << args << " left " << e.path();
    }
    fs::remove_all(scratch / "out");
  }
  // the report that could not be written left the one there
  EXPECT_EQ(Slurp(*dir_ / "campaign/summary.csv"), report_before);
}

// Settling stopped at the shortest time allowed (one hold window, 0.1 s), tilted parts have not
// yet come to rest against their holes' walls: the frame is not of a settled tray.
TEST_F(Commands, RenderStrictIsThreeWhenAPartDoesNotSettle) {
  const fs::path scratch = Scratch("exit_codes_strict");
  std::ofstream(scratch / "unsettled.yaml") << "seed: 4\ntray:\n  rows: 3\n  cols: 3\n"
                                            << "tilt:\n  fraction: 1\n  min_deg: 8\n  max_deg: 12\n"
                                            << "physics:\n  settle_max_s: 0.1\n";
  const std::string scene = (scratch / "unsettled.yaml").string();
  const CliRun strict =
      Traytwin("render --strict --scene " + scene + " --out " + (scratch / "a").string(), scratch);
  EXPECT_EQ(strict.status, 3) << strict.out << strict.err;
  EXPECT_THAT(strict.out, HasSubstr("SOME PARTS DID NOT SETTLE"));
  EXPECT_TRUE(fs::exists(scratch / "a/depth.png")) << "the frame is written all the same";
  const CliRun lax =
      Traytwin("render --scene " + scene + " --out " + (scratch / "b").string(), scratch);
  EXPECT_EQ(lax.status, 0) << lax.out << lax.err;
  EXPECT_THAT(lax.out, HasSubstr("SOME PARTS DID NOT SETTLE"));
  // the same cell given time to settle passes --strict
  const CliRun settled = Traytwin(
      "render --strict --scene " + Scene() + " --out " + (scratch / "c").string(), scratch);
  EXPECT_EQ(settled.status, 0) << settled.out << settled.err;
  EXPECT_THAT(settled.out, HasSubstr("all parts at rest in their holes"));
}

TEST_F(Commands, ASlurmVariableThatIsNoTaskIsBadInput) {
  const fs::path scratch = Scratch("exit_codes_slurm");
  const std::string args =
      "stress --scene " + Scene() + " --configs 3 --out " + (scratch / "out").string();
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"SLURM_ARRAY_TASK_ID=x SLURM_ARRAY_TASK_COUNT=3",
       "SLURM_ARRAY_TASK_ID: 'x' is not a whole number"},
      {"SLURM_ARRAY_TASK_ID=1 SLURM_ARRAY_TASK_COUNT=three",
       "SLURM_ARRAY_TASK_COUNT: 'three' is not a whole number"},
      {"SLURM_ARRAY_TASK_ID=5 SLURM_ARRAY_TASK_COUNT=3",
       "SLURM_ARRAY_TASK_ID: 5 is not a task of the array"},
      {"SLURM_ARRAY_TASK_ID=2", "SLURM_ARRAY_TASK_COUNT: missing"},
  };
  for (const auto& [env, message] : cases) {
    const CliRun r = Traytwin(args, scratch, env);
    EXPECT_EQ(r.status, 2) << env;
    EXPECT_THAT(r.err, HasSubstr(message)) << env;
    EXPECT_FALSE(fs::exists(scratch / "out")) << env;
  }
  // a stepped array: tasks 10, 12, 14 are shards 0, 1, 2 of 3
  const CliRun stepped = Traytwin(args, scratch,
                                  "SLURM_ARRAY_TASK_ID=14 SLURM_ARRAY_TASK_MIN=10 "
                                  "SLURM_ARRAY_TASK_STEP=2 SLURM_ARRAY_TASK_COUNT=3");
  EXPECT_EQ(stepped.status, 0) << stepped.err;
  EXPECT_TRUE(fs::exists(scratch / "out/results.2-of-3.jsonl"));
}

// The commands that write one file (perceive, eval, export-mjcf), with --out each kind of path.
std::vector<std::string> OneFileCommands(const std::string& scene, const std::string& frame,
                                         const std::string& poses, const std::string& out) {
  return {"perceive --frame " + frame + " --scene " + scene + " --out " + out,
          "eval --frame " + frame + " --poses " + poses + " --out " + out,
          "export-mjcf --scene " + scene + " --out " + out};
}

TEST_F(Commands, ASymbolicLinkOutputIsWrittenThroughAndStaysALink) {
  MakeFrame();
  const fs::path scratch = Scratch("outputs_link");
  for (const std::string& args :
       OneFileCommands(Scene(), Frame(), Poses(), (scratch / "link").string())) {
    fs::remove_all(scratch / "sub");
    fs::create_directories(scratch / "sub");
    std::ofstream(scratch / "sub/target") << "old";
    fs::permissions(scratch / "sub/target",
                    fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read);
    fs::remove(scratch / "link");
    fs::create_symlink("sub/target", scratch / "link");
    const CliRun r = Traytwin(args, scratch);
    ASSERT_EQ(r.status, 0) << args << "\n" << r.err;
    EXPECT_TRUE(fs::is_symlink(scratch / "link")) << args;
    EXPECT_EQ(fs::read_symlink(scratch / "link"), "sub/target") << args;
    const std::string written = Slurp(scratch / "sub/target");
    EXPECT_GT(written.size(), 100u) << args;
    EXPECT_TRUE(written[0] == '{' || written.rfind("<mujoco", 0) == 0)
        << args << ": " << written.substr(0, 40);
    EXPECT_EQ(fs::status(scratch / "sub/target").permissions() & fs::perms::all,
              fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read)
        << args;
    EXPECT_EQ(std::distance(fs::directory_iterator(scratch / "sub"), fs::directory_iterator()), 1)
        << args;
    // a link to a file not made yet: the file is made, the link kept
    fs::remove(scratch / "sub/target");
    ASSERT_EQ(Traytwin(args, scratch).status, 0) << args;
    EXPECT_TRUE(fs::is_symlink(scratch / "link")) << args;
    EXPECT_TRUE(fs::is_regular_file(scratch / "sub/target")) << args;
  }
}

// A FIFO (which would block a writer until someone reads it) and a directory are refused,
// before the work, and left as they were.
TEST_F(Commands, AFifoOrDirectoryOutputIsRefusedWithoutHanging) {
  MakeFrame();
  const fs::path scratch = Scratch("outputs_fifo");
  const fs::path fifo = scratch / "fifo";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0644), 0);
  fs::create_directories(scratch / "dir");
  for (const auto& [out, what] :
       {std::pair{fifo, "is a FIFO"}, std::pair{scratch / "dir", "is a directory"}}) {
    for (const std::string& args : OneFileCommands(Scene(), Frame(), Poses(), out.string())) {
      const CliRun r = Traytwin(args, scratch, "timeout 60");
      EXPECT_EQ(r.status, 2) << args << "\n" << r.err;
      EXPECT_THAT(r.err, HasSubstr("--out: " + out.string() + " " + what)) << args;
      EXPECT_THAT(r.out, Not(HasSubstr("wrote"))) << args;
    }
  }
  EXPECT_TRUE(fs::is_fifo(fifo));
  EXPECT_TRUE(fs::is_empty(scratch / "dir"));
}

// Character devices are written through, never replaced: a null device takes the output, a
// full one fails it (ENOSPC, a failure). The nodes are made in a scratch directory, so a
// regression could only ever replace those; making them needs CAP_MKNOD.
TEST_F(Commands, ACharacterDeviceOutputIsWrittenThroughNotReplaced) {
  MakeFrame();
  const fs::path scratch = Scratch("outputs_device");
  const fs::path null = scratch / "null", full = scratch / "full";
  if (mknod(null.c_str(), S_IFCHR | 0666, makedev(1, 3)) != 0 ||
      mknod(full.c_str(), S_IFCHR | 0666, makedev(1, 7)) != 0) {
    GTEST_SKIP() << "cannot make device nodes here (needs root, and a file system without nodev)";
  }
  if (std::system(("echo probe > " + null.string() + " 2> /dev/null").c_str()) != 0) {
    GTEST_SKIP() << "device nodes do not open here (a nodev mount)";
  }
  fs::create_symlink("null", scratch / "link_to_null");
  for (const fs::path& out : {null, scratch / "link_to_null"}) {
    for (const std::string& args : OneFileCommands(Scene(), Frame(), Poses(), out.string())) {
      const CliRun r = Traytwin(args, scratch);
      EXPECT_EQ(r.status, 0) << args << "\n" << r.err;
    }
  }
  for (const std::string& args : OneFileCommands(Scene(), Frame(), Poses(), full.string())) {
    const CliRun r = Traytwin(args, scratch);
    EXPECT_EQ(r.status, 1) << args << "\n" << r.err;
    EXPECT_THAT(r.err, HasSubstr(full.string() + ": cannot write (0 of ")) << args;
    EXPECT_THAT(r.err, HasSubstr("No space left on device")) << args;
  }
  for (const fs::path& node : {null, full}) {
    struct stat st;
    ASSERT_EQ(lstat(node.c_str(), &st), 0);
    EXPECT_TRUE(S_ISCHR(st.st_mode)) << node;
  }
  EXPECT_TRUE(fs::is_symlink(scratch / "link_to_null"));
  EXPECT_EQ(std::distance(fs::directory_iterator(scratch), fs::directory_iterator()),
            5);             // + stdout, stderr
  fs::remove_all(scratch);  // no device nodes left lying about
}

}  // namespace
}  // namespace traytwin::cli_test

// stock_mujoco_step [--seconds S] FILE.xml...
//
// Steps each exported file (traytwin export-mjcf) in MuJoCo as it ships, with plain mj_step
// from its `settled` keyframe, and counts the parts that end more than 0.5 mm or 0.5 degrees
// from where they started. This program links MuJoCo alone: none of traytwin's run-time
// collision functions can be installed in it. Exit status 0 when every part of every file
// stayed, 1 when some moved or MuJoCo warned (a full contact buffer, an instability), 2 on
// bad input.

#include <mujoco/mujoco.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace {

constexpr double kMaxShift = 0.5e-3;                       // m
constexpr double kMaxTurn = 0.5 * 3.14159265358979 / 180;  // rad

void FailOnError(const char* message) {
  std::fprintf(stderr, "MuJoCo error: %s\n", message);
  std::exit(2);
}

void PrintWarning(const char* message) { std::fprintf(stderr, "MuJoCo warning: %s\n", message); }

struct Drift {
  int parts = 0;
  int out = 0;
  int worst = -1;
  double shift = 0;  // m, the largest
  double turn = 0;   // rad, the largest
};

// The free-joint qpos addresses of the bodies named part_<k>, in body order.
std::vector<int> PartAddresses(const mjModel* m) {
  std::vector<int> adr;
  for (int b = 1; b < m->nbody; ++b) {
    const char* name = mj_id2name(m, mjOBJ_BODY, b);
    if (!name || std::strncmp(name, "part_", 5) != 0 || m->body_jntnum[b] != 1) continue;
    const int j = m->body_jntadr[b];
    if (m->jnt_type[j] == mjJNT_FREE) adr.push_back(m->jnt_qposadr[j]);
  }
  return adr;
}

Drift Compare(const mjtNum* q0, const mjtNum* q1, const std::vector<int>& parts) {
  Drift drift;
  drift.parts = static_cast<int>(parts.size());
  for (int k = 0; k < drift.parts; ++k) {
    const mjtNum* a = q0 + parts[k];
    const mjtNum* b = q1 + parts[k];
    const double shift = std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                                   (a[2] - b[2]) * (a[2] - b[2]));
    const double dot = std::fabs(a[3] * b[3] + a[4] * b[4] + a[5] * b[5] + a[6] * b[6]);
    const double turn = 2 * std::acos(std::fmin(1.0, dot));
    if (shift > kMaxShift || turn > kMaxTurn) ++drift.out;
    if (shift > drift.shift || turn > drift.turn) drift.worst = k;
    drift.shift = std::fmax(drift.shift, shift);
    drift.turn = std::fmax(drift.turn, turn);
  }
  return drift;
}

// 0: every part stayed; 1: some moved or MuJoCo warned; 2: the file is not one to step.
int StepFile(const char* path, double seconds) {
  char error[1000] = "";
  mjModel* m = mj_loadXML(path, nullptr, error, sizeof error);
  if (!m) {
    std::fprintf(stderr, "%s: does not load: %s\n", path, error);
    return 2;
  }
  const int key = mj_name2id(m, mjOBJ_KEY, "settled");
  const std::vector<int> parts = PartAddresses(m);
  if (key < 0 || parts.empty()) {
    std::fprintf(stderr, "%s: %s\n", path,
                 key < 0 ? "no keyframe 'settled' (write it with traytwin export-mjcf)"
                         : "no free bodies named part_<k>");
    mj_deleteModel(m);
    return 2;
  }
  mjData* d = mj_makeData(m);
  mj_resetDataKeyframe(m, d, key);
  const std::vector<mjtNum> q0(d->qpos, d->qpos + m->nq);
  const auto start = std::chrono::steady_clock::now();
  while (d->time < seconds - 0.5 * m->opt.timestep) mj_step(m, d);
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const Drift drift = Compare(q0.data(), d->qpos, parts);
  int warnings = 0;
  for (int w : {mjWARN_CONTACTFULL, mjWARN_CNSTRFULL, mjWARN_BADQACC}) {
    warnings += d->warning[w].number;
  }
  std::printf(
      "%s: %d of %d parts out of their holes after %.1f s of mj_step (largest drift %.4f mm, "
      "%.4f deg, part_%d; %d MuJoCo warnings; %.1f s wall)\n",
      path, drift.out, drift.parts, d->time, drift.shift * 1e3, drift.turn * 180 / M_PI,
      drift.worst, warnings, wall);
  mj_deleteData(d);
  mj_deleteModel(m);
  return drift.out > 0 || warnings > 0 ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  mju_user_error = FailOnError;
  mju_user_warning = PrintWarning;
  double seconds = 10;
  std::vector<const char*> files;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--seconds") == 0 && i + 1 < argc) {
      char* end = nullptr;
      seconds = std::strtod(argv[++i], &end);
      if (*end != '\0' || !(seconds > 0 && seconds <= 3600)) {
        std::fprintf(stderr, "--seconds: '%s' is out of range; allowed (0, 3600]\n", argv[i]);
        return 2;
      }
    } else {
      files.push_back(argv[i]);
    }
  }
  if (files.empty()) {
    std::fprintf(stderr, "usage: stock_mujoco_step [--seconds S] FILE.xml...\n");
    return 2;
  }
  int status = 0;
  for (const char* f : files) status = std::max(status, StepFile(f, seconds));
  return status;
}

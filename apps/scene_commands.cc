// traytwin export-mjcf and traytwin scene.

#include <cstdio>
#include <cstdlib>

#include "apps/commands.h"
#include "common/errors.h"
#include "common/input_checks.h"
#include "common/output_file.h"
#include "sim/mjcf_export.h"
#include "sim/scene.h"

namespace traytwin::apps {

std::vector<sim::SceneOverride> ParseSetFlags(const std::vector<std::string>& set) {
  std::vector<sim::SceneOverride> overrides;
  for (const std::string& kv : set) {
    const size_t eq = kv.find('=');
    if (eq == std::string::npos || eq == 0) {
      throw InputError("", 0, "--set",
                       "'" + Excerpt(kv) + "' is not KEY=VALUE (camera.noise.dropout=0.05)");
    }
    overrides.push_back({kv.substr(0, eq), kv.substr(eq + 1)});
  }
  return overrides;
}

sim::Scene LoadSceneWithSetFlags(const std::string& file, const std::vector<std::string>& set) {
  const std::vector<sim::SceneOverride> overrides = ParseSetFlags(set);
  return overrides.empty() ? sim::LoadScene(file)
                           : sim::LoadSceneWithOverrides(file, overrides, file);
}

void ApplySeed(const std::optional<int>& seed, sim::Scene* scene) {
  if (!seed) return;
  if (*seed < 0)
    throw InputError("", 0, "--seed",
                     std::to_string(*seed) + " is out of range; allowed [0, 2147483647]");
  scene->seed = *seed;
}

sim::GlBackend GlBackendFlag(const std::string& value) {
  if (value != "auto" && value != "egl" && value != "osmesa") {
    throw InputError("", 0, "--gl", "'" + Excerpt(value) + "' is not one of: auto, egl, osmesa");
  }
  if (value == "auto") {
    const char* env = std::getenv("TRAYTWIN_GL");
    return sim::ParseGlBackend(env ? env : "");
  }
  return sim::ParseGlBackend(value);
}

void CheckOutputFlag(const std::string& flag, const std::string& path) {
  try {
    CheckOutputPath(path);
  } catch (const InputError& e) {
    throw InputError("", 0, flag, e.file().empty() ? e.message() : path + " " + e.message());
  }
}

void ApplyDetector(const std::optional<std::string>& name, perception::DetectorOptions* options) {
  if (!name) return;
  if (*name == "classical")
    options->kind = perception::DetectorKind::kClassical;
  else if (*name == "oracle")
    options->kind = perception::DetectorKind::kOracle;
  else if (*name == "onnx")
    options->kind = perception::DetectorKind::kOnnx;
  else
    throw InputError("", 0, "--detector",
                     "'" + Excerpt(*name) + "' is not one of: classical, oracle, onnx");
}

int ExportMjcf(const ExportMjcfArgs& args) {
  CheckOutputFlag("--out", args.out);
  sim::Scene scene = sim::LoadScene(args.scene);
  ApplySeed(args.seed, &scene);
  const sim::StockMjcf file = sim::ExportStockMjcf(scene);
  WriteOutputFile(args.out, file.xml);
  int resting = 0;
  for (const sim::PartSettle& p : file.settle.parts) resting += p.at_rest && p.in_hole;
  std::printf(
      "wrote %s (%d bodies, %d geoms, %d keyframes) for stock MuJoCo 2.2.2\n"
      "  parts: %d of %zu settled in their holes after %.2f s; the file starts there (qpos0)\n"
      "  keyframes: 'settled' (qpos0, ctrl 0), 'park' (qpos0, gripper held open)\n"
      "  arm: parked at qpos0; ctrl is each joint's target offset from park, 0 holds it\n"
      "  open it: mujoco-simulate %s\n",
      args.out.c_str(), file.nbody, file.ngeom, file.nkey, resting, file.settle.parts.size(),
      file.settle.sim_time, args.out.c_str());
  return kOk;
}

int ShowScene(const SceneArgs& args) {
  if (args.schema) {
    std::fputs(sim::DescribeSceneSchema().c_str(), stdout);
    return kOk;
  }
  const sim::Scene scene = args.scene.empty() ? sim::Scene{} : sim::LoadScene(args.scene);
  if (args.scene.empty()) sim::ValidateScene(scene, yaml::SourceMap("defaults"));
  std::fputs(sim::SaveScene(scene).c_str(), stdout);
  return kOk;
}

}  // namespace traytwin::apps

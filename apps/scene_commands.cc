// traytwin export-mjcf and traytwin scene.

#include <cstdio>

#include "apps/commands.h"
#include "perception/json_io.h"
#include "sim/cell.h"
#include "sim/scene.h"

namespace traytwin::apps {

int ExportMjcf(const ExportMjcfArgs& args) {
  sim::Scene scene = sim::LoadScene(args.scene);
  if (args.seed) scene.seed = *args.seed;
  // compiling the model proves the file loads in MuJoCo before it is written
  const sim::Cell cell(scene);
  perception::WriteFileAtomically(args.out, cell.mjcf());
  std::printf("wrote %s (%d bodies, %d geoms); view it with MuJoCo's simulate, keyframe 'park'\n",
              args.out.c_str(), cell.model()->nbody, cell.model()->ngeom);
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

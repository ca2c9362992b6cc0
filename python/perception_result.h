#pragma once
// What traytwin.perceive returns: perception's result on a frame and the tray it used.

#include <optional>
#include <string>

#include "apps/frame_tasks.h"
#include "io/poses_io.h"
#include "perception/ground_truth.h"
#include "sim/scene.h"

namespace traytwin::python {

struct PerceptionResult {
  apps::ScenePerception perceived;
  perception::TrayPrior tray;

  nlohmann::json Json() const {
    return io::PosesJson(perceived.result, tray, perceived.detector, perceived.part,
                         perceived.mesh_path);
  }
  io::PosesFile Poses() const {
    return io::PosesOf(perceived.result, perceived.detector, perceived.part, perceived.mesh_path);
  }
};

/// traytwin.perceive; `detector` overrides the scene's. Releases the GIL while it runs.
PerceptionResult Perceive(sim::Scene scene, const perception::Frame& frame,
                          const perception::TrayPrior& tray, const perception::GroundTruth* truth,
                          const std::optional<std::string>& detector);

}  // namespace traytwin::python

#pragma once
/// Owning handles for MuJoCo objects, error handling, and loading MJCF from memory.
///
/// MuJoCo's default error handler waits for "Press Enter" and writes MUJOCO_LOG.TXT into the
/// working directory. `InstallMujocoHandlers` replaces both: errors throw `MujocoError`,
/// warnings are kept (per thread) for the caller to read with `TakeMujocoWarnings` and are
/// never printed by MuJoCo itself. Every function here installs them first.

#include <mujoco/mujoco.h>

#include <Eigen/Geometry>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace traytwin::sim {

class MujocoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
using ModelPtr = std::unique_ptr<mjModel, ModelDeleter>;
using DataPtr = std::unique_ptr<mjData, DataDeleter>;

/// Idempotent and thread-safe.
void InstallMujocoHandlers();

/// MuJoCo warnings raised on this thread since the last call.
std::vector<std::string> TakeMujocoWarnings();

/// Compiles MJCF text. Throws MujocoError with MuJoCo's message when it does not compile.
ModelPtr LoadModelFromXml(const std::string& xml);

DataPtr MakeData(const mjModel* m);

/// Pose of body `body` in the world after mj_kinematics (xpos, xmat).
Eigen::Isometry3d BodyPose(const mjData* d, int body);

/// Id of a named object; throws MujocoError when there is none.
int RequireId(const mjModel* m, mjtObj type, const std::string& name);

}  // namespace traytwin::sim

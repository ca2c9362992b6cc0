#include "sim/mujoco_runtime.h"

#include <cstring>
#include <mutex>

#include "sim/contact_filter.h"
#include "sim/mjcf_builder.h"
#include "sim/pad_contact.h"
#include "sim/plane_cylinder.h"

namespace traytwin::sim {
namespace {

thread_local std::vector<std::string> t_warnings;

void OnError(const char* message) { throw MujocoError(std::string("MuJoCo error: ") + message); }

void OnWarning(const char* message) { t_warnings.emplace_back(message); }

struct VfsDeleter {
  void operator()(mjVFS* vfs) const {
    mj_deleteVFS(vfs);
    delete vfs;
  }
};

}  // namespace

void InstallMujocoHandlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_error = OnError;
    mju_user_warning = OnWarning;
  });
  InstallContactFilter();
  InstallRobustPlaneCylinder();
  InstallPadCylinderContact(kGroupRobot);
}

std::vector<std::string> TakeMujocoWarnings() {
  std::vector<std::string> out;
  out.swap(t_warnings);
  return out;
}

ModelPtr LoadModelFromXml(const std::string& xml) {
  InstallMujocoHandlers();
  // mjVFS holds fixed arrays of about 2 MB: keep it off the stack
  std::unique_ptr<mjVFS, VfsDeleter> vfs(new mjVFS);
  mj_defaultVFS(vfs.get());
  const char* name = "traytwin_scene.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), name, static_cast<int>(xml.size())) != 0) {
    throw MujocoError("cannot allocate the in-memory MJCF file");
  }
  const int index = mj_findFileVFS(vfs.get(), name);
  std::memcpy(vfs->filedata[index], xml.data(), xml.size());
  char error[1024] = "";
  mjModel* m = mj_loadXML(name, vfs.get(), error, sizeof error);
  if (!m) throw MujocoError(std::string("MJCF does not compile: ") + error);
  return ModelPtr(m);
}

DataPtr MakeData(const mjModel* m) {
  InstallMujocoHandlers();
  mjData* d = mj_makeData(m);
  if (!d) throw MujocoError("cannot allocate mjData");
  return DataPtr(d);
}

Eigen::Isometry3d BodyPose(const mjData* d, int body) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 3; ++i) {
    X.translation()[i] = d->xpos[3 * body + i];
    for (int j = 0; j < 3; ++j) X.linear()(i, j) = d->xmat[9 * body + 3 * i + j];
  }
  return X;
}

int RequireId(const mjModel* m, mjtObj type, const std::string& name) {
  const int id = mj_name2id(m, type, name.c_str());
  if (id < 0) throw MujocoError("the model has no object named '" + name + "'");
  return id;
}

}  // namespace traytwin::sim

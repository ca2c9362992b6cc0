// traytwin.Scene: load, check, change and save scene files.

#include <pybind11/stl.h>

#include <filesystem>
#include <vector>

#include "apps/commands.h"
#include "common/errors.h"
#include "common/output_file.h"
#include "python/bindings.h"
#include "sim/scene.h"

namespace traytwin::python {

namespace py = pybind11;

namespace {

// overrides as a list of "KEY=VALUE" strings, or a dict of key to value (the value's str(),
// in the file's unit: 15, "[0, 0, 900]", [0, 0, 900])
std::vector<sim::SceneOverride> OverridesOf(const py::object& set) {
  if (set.is_none()) return {};
  if (py::isinstance<py::dict>(set)) {
    std::vector<sim::SceneOverride> out;
    for (const auto& [key, value] : set.cast<py::dict>()) {
      std::string text = py::str(value);
      if (py::isinstance<py::bool_>(value)) text = value.cast<bool>() ? "true" : "false";
      out.push_back({py::str(key), text});
    }
    return out;
  }
  if (py::isinstance<py::str>(set))
    throw InputError("", 0, "set", "give a list of KEY=VALUE strings or a dict, not one string");
  std::vector<std::string> items;
  try {
    items = set.cast<std::vector<std::string>>();
  } catch (const py::cast_error&) {
    throw InputError("", 0, "set", "give a list of KEY=VALUE strings or a dict");
  }
  return apps::ParseSetFlags(items);
}

sim::Scene Load(const std::string& path, const py::object& set) {
  const std::vector<sim::SceneOverride> overrides = OverridesOf(set);
  return overrides.empty() ? sim::LoadScene(path)
                           : sim::LoadSceneWithOverrides(path, overrides, path);
}

sim::Scene WithOverrides(const sim::Scene& scene, const py::object& set, const std::string& name) {
  return sim::LoadSceneTextWithOverrides(sim::SaveScene(scene), OverridesOf(set), name,
                                         scene.base_dir);
}

}  // namespace

void BindScene(py::module_& m) {
  py::class_<sim::Scene>(m, "Scene",
                         "A cell: tray, parts, camera, robot, gripper, physics and perception "
                         "options (the scene file of `traytwin scene`). Scene() is the defaults.")
      .def(py::init<>())
      .def_static("load", &Load, py::arg("path"), py::arg("set") = py::none(),
                  "Loads and checks a scene file; `set` overrides keys as --set does: a list of "
                  "'KEY=VALUE' strings or a dict {key: value}, in the file's units. Raises "
                  "InputError naming the file, line, key and allowed range.")
      .def_static(
          "from_yaml",
          [](const std::string& text, const std::string& name, const std::string& base_dir) {
            return sim::LoadSceneText(text, name, base_dir);
          },
          py::arg("text"), py::arg("name") = "<string>", py::arg("base_dir") = "",
          "A scene from YAML text; `name` stands for the file in messages, `base_dir` is where "
          "relative paths (a part mesh) are found.")
      .def("with_overrides", &WithOverrides, py::arg("set"), py::arg("name") = "<overrides>",
           "A copy with keys overridden (as Scene.load's `set`), checked as a whole.")
      .def(
          "validate", [](const sim::Scene& s) { sim::CheckScene(s); },
          "Checks every field against its range and the checks between fields; raises "
          "InputError naming the key.")
      .def("yaml", &sim::SaveScene, "The YAML text of every field, with its meaning.")
      .def(
          "save",
          [](const sim::Scene& s, const std::string& path) {
            WriteOutputFile(path, sim::SaveScene(s));
          },
          py::arg("path"))
      .def_property(
          "seed", [](const sim::Scene& s) { return s.seed; },
          [](sim::Scene& s, int seed) { apps::ApplySeed(seed, &s); },
          "Seed of the occupancy, tilts, noise and fits, [0, 2147483647].")
      .def_readwrite("base_dir", &sim::Scene::base_dir,
                     "Folder relative paths are found from ('' for the working directory).")
      .def("__repr__", [](const sim::Scene& s) {
        return "<traytwin.Scene " + std::to_string(s.tray.rows) + "x" +
               std::to_string(s.tray.cols) + " tray, seed " + std::to_string(s.seed) + ">";
      });
  m.def("scene_keys", &sim::SceneKeys, "Every dotted scene key that overrides accept.");
}

}  // namespace traytwin::python

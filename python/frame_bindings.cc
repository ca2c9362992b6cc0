// traytwin.Camera, Frame, TrayPrior and GroundTruth: a frame and what comes with it, from the
// simulator, from a frame directory or from NumPy arrays.

#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <optional>

#include "common/errors.h"
#include "common/json_io.h"
#include "io/frame_io.h"
#include "io/ground_truth_io.h"
#include "io/tray_prior_io.h"
#include "perception/frame.h"
#include "perception/ground_truth.h"
#include "perception/tray_prior.h"
#include "python/bindings.h"
#include "python/convert.h"

namespace traytwin::python {

namespace py = pybind11;
using perception::CameraInfo;
using perception::Frame;
using perception::GroundTruth;
using perception::TrayPrior;

namespace {

nlohmann::json CameraJson(const CameraInfo& c) {
  const auto& k = c.intrinsics;
  return {{"width", k.width},
          {"height", k.height},
          {"fx", k.fx},
          {"fy", k.fy},
          {"cx", k.cx},
          {"cy", k.cy},
          {"depth_scale", c.depth_scale},
          {"X_WC", PoseToJson(c.X_WC)}};
}

CameraInfo MakeCamera(int width, int height, double fx, double fy, double cx, double cy,
                      double depth_scale, const std::optional<Eigen::Matrix4d>& X_WC) {
  CameraInfo c;
  c.intrinsics = {width, height, fx, fy, cx, cy};
  c.depth_scale = depth_scale;
  if (X_WC) c.X_WC.matrix() = *X_WC;
  // the checks of camera.json: sizes, focal lengths, principal point, depth unit, a rigid pose
  return io::CameraFromJson(CameraJson(c), "Camera");
}

Eigen::Matrix3d K(const CameraInfo& c) {
  const auto& k = c.intrinsics;
  Eigen::Matrix3d m;
  m << k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1;
  return m;
}

Frame MakeFrame(const py::array& rgb, const py::array& depth, const CameraInfo& camera,
                const std::optional<py::array>& mask) {
  const int w = camera.intrinsics.width, h = camera.intrinsics.height;
  Frame f;
  f.camera = camera;
  f.rgb = RgbFromArray(rgb, w, h, "rgb");
  f.depth = DepthFromArray(depth, w, h, camera.depth_scale, "depth");
  if (mask) f.mask = MaskFromArray(*mask, w, h, "mask");
  return f;
}

void BindCamera(py::module_& m) {
  py::class_<CameraInfo>(m, "Camera",
                         "Pinhole camera, OpenCV axes (x right, y down, z forward), no distortion; "
                         "pixels, and metres per depth unit.")
      .def(py::init(&MakeCamera), py::arg("width"), py::arg("height"), py::arg("fx"), py::arg("fy"),
           py::arg("cx"), py::arg("cy"), py::arg("depth_scale") = 0.001,
           py::arg("X_WC") = py::none(),
           "Checked as camera.json is; X_WC: 4x4 pose of the camera in the world (identity).")
      .def_property_readonly("width", [](const CameraInfo& c) { return c.intrinsics.width; })
      .def_property_readonly("height", [](const CameraInfo& c) { return c.intrinsics.height; })
      .def_property_readonly("fx", [](const CameraInfo& c) { return c.intrinsics.fx; })
      .def_property_readonly("fy", [](const CameraInfo& c) { return c.intrinsics.fy; })
      .def_property_readonly("cx", [](const CameraInfo& c) { return c.intrinsics.cx; })
      .def_property_readonly("cy", [](const CameraInfo& c) { return c.intrinsics.cy; })
      .def_readonly("depth_scale", &CameraInfo::depth_scale)
      .def_property_readonly("K", &K, "3x3 intrinsic matrix.")
      .def_property_readonly(
          "X_WC", [](const CameraInfo& c) -> Eigen::Matrix4d { return c.X_WC.matrix(); },
          "4x4 pose of the camera in the world.")
      .def("to_dict", [](const CameraInfo& c) { return ToPython(CameraJson(c)); });
  m.def("read_camera", &io::ReadCameraJson, py::arg("path"), "Reads a camera.json.");
}

void BindFrameClass(py::module_& m) {
  py::class_<Frame>(m, "Frame", "One RGB-D frame: colour, depth, instance mask and the camera.")
      .def(py::init(&MakeFrame), py::arg("rgb"), py::arg("depth"), py::arg("camera"),
           py::arg("mask") = py::none(),
           "rgb: H x W x 3 uint8 (RGB order); depth: H x W float metres (NaN or 0: none) or uint16 "
           "units of camera.depth_scale; mask: H x W uint16 instance ids (optional).")
      .def_readonly("camera", &Frame::camera)
      .def_property_readonly("rgb", [](const Frame& f) { return ImageToArray(f.rgb); })
      .def_property_readonly(
          "depth", [](const Frame& f) { return DepthToMetres(f.depth, f.camera.depth_scale); },
          "H x W float32 metres along the optical axis; NaN where there is no depth.")
      .def_property_readonly(
          "depth_raw", [](const Frame& f) { return ImageToArray(f.depth); },
          "H x W uint16 as depth.png holds it (metres = value x depth_scale, 0: none).")
      .def_property_readonly(
          "mask",
          [](const Frame& f) -> py::object {
            if (f.mask.empty()) return py::none();
            return ImageToArray(f.mask);
          },
          "H x W uint16 instance ids (gt.json's mask_id, 0: no part), or None.")
      .def(
          "write", [](const Frame& f, const std::string& dir) { io::WriteFrame(dir, f); },
          py::arg("dir"),
          "Writes rgb.png, depth.png, camera.json (and mask.png) into a frame directory.");
  m.def("read_frame", &io::ReadFrame, py::arg("dir"),
        "Reads a frame directory (rgb.png, depth.png, camera.json, optional mask.png).");
}

void BindTruth(py::module_& m) {
  py::class_<TrayPrior>(m, "TrayPrior", "The tray's calibrated hole array (tray.json), metres.")
      .def_readonly("rows", &TrayPrior::rows)
      .def_readonly("cols", &TrayPrior::cols)
      .def_readonly("pitch", &TrayPrior::pitch)
      .def_readonly("hole_diameter", &TrayPrior::hole_diameter)
      .def_readonly("hole_depth", &TrayPrior::hole_depth)
      .def_property_readonly(
          "X_WT", [](const TrayPrior& t) -> Eigen::Matrix4d { return t.X_WT.matrix(); },
          "4x4 pose of the tray's top-surface centre in the world.")
      .def_property_readonly(
          "holes",
          [](const TrayPrior& t) {
            py::list holes;
            for (const auto& h : t.holes) {
              holes.append(py::dict(py::arg("hole") = py::make_tuple(h.hole[0], h.hole[1]),
                                    py::arg("p_W") = Eigen::Vector3d(h.p_W)));
            }
            return holes;
          },
          "Row-major list of {'hole': (row, col), 'p_W': centre of the hole's top edge}.")
      .def(
          "write", [](const TrayPrior& t, const std::string& path) { io::WriteTrayPrior(path, t); },
          py::arg("path"));
  m.def("read_tray", &io::ReadTrayPrior, py::arg("path"), "Reads a tray.json.");

  py::class_<GroundTruth>(m, "GroundTruth", "Where every part really is (gt.json).")
      .def_readonly("seed", &GroundTruth::seed)
      .def_property_readonly(
          "parts", [](const GroundTruth& g) { return ToPython(io::GroundTruthJson(g)["parts"]); },
          "One dict per part, as gt.json's parts (X_WP as 4 rows, metres; tilt_deg).")
      .def("to_dict", [](const GroundTruth& g) { return ToPython(io::GroundTruthJson(g)); })
      .def(
          "write",
          [](const GroundTruth& g, const std::string& path) { io::WriteGroundTruth(path, g); },
          py::arg("path"));
  m.def(
      "read_ground_truth",
      [](const std::string& path, const TrayPrior* tray) {
        return io::ReadGroundTruth(path, tray);
      },
      py::arg("path"), py::arg("tray") = nullptr,
      "Reads a gt.json; `tray` (optional) bounds its holes.");
}

}  // namespace

void BindFrame(py::module_& m) {
  BindCamera(m);
  BindFrameClass(m);
  BindTruth(m);
}

}  // namespace traytwin::python

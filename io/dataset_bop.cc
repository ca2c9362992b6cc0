// BOP: scene_camera, scene_gt, scene_gt_info, masks and the model (PLY, models_info).

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "common/errors.h"
#include "common/json_io.h"
#include "common/output_file.h"
#include "common/units.h"
#include "io/dataset_files.h"
#include "io/frame_io.h"

namespace traytwin::io::dataset_files {

using perception::CameraInfo;
using perception::CameraIntrinsics;
namespace {

// Per vertex, the unit outward normal: the sum of its faces' normals weighted by their areas
// (faces counter-clockwise from outside); +z for a vertex no face of any area touches.
std::vector<Eigen::Vector3d> VertexNormals(const TriangleMesh& mesh) {
  std::vector<Eigen::Vector3d> n(mesh.vertices.size(), Eigen::Vector3d::Zero());
  for (const auto& f : mesh.faces) {
    const Eigen::Vector3d &a = mesh.vertices[f[0]], &b = mesh.vertices[f[1]],
                          &c = mesh.vertices[f[2]];
    const Eigen::Vector3d twice_area_normal = (b - a).cross(c - a);
    for (int k : f) n[k] += twice_area_normal;
  }
  for (Eigen::Vector3d& v : n)
    v = v.norm() > 0 ? Eigen::Vector3d(v.normalized()) : Eigen::Vector3d::UnitZ();
  return n;
}

// ASCII PLY as the BOP toolkit's inout.load_ply and save_ply read and write it: x y z in
// millimetres, nx ny nz, triangles as `vertex_indices`.
void WritePly(const TriangleMesh& mesh, const fs::path& path) {
  const std::vector<Eigen::Vector3d> normals = VertexNormals(mesh);
  std::ostringstream o;
  o << "ply\nformat ascii 1.0\ncomment traytwin part model, millimetres\n"
    << "element vertex " << mesh.vertices.size()
    << "\nproperty float x\nproperty float y\nproperty float z\n"
    << "property float nx\nproperty float ny\nproperty float nz\n"
    << "element face " << mesh.faces.size()
    << "\nproperty list uchar int vertex_indices\nend_header\n";
  char buf[160];
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Eigen::Vector3d &v = mesh.vertices[i], &n = normals[i];
    std::snprintf(buf, sizeof buf, "%.6f %.6f %.6f %.7f %.7f %.7f\n", 1e3 * v.x(), 1e3 * v.y(),
                  1e3 * v.z(), n.x(), n.y(), n.z());
    o << buf;
  }
  for (const auto& f : mesh.faces) o << "3 " << f[0] << ' ' << f[1] << ' ' << f[2] << '\n';
  WriteOutputFile(path.string(), o.str());
}

json ModelInfo(const DatasetModel& model) {
  const Eigen::Vector3d lo = model.mesh.Min() * 1e3, hi = model.mesh.Max() * 1e3;
  double diameter = 0;
  const auto& v = model.mesh.vertices;
  for (size_t i = 0; i < v.size(); ++i) {
    for (size_t k = i + 1; k < v.size(); ++k) diameter = std::max(diameter, (v[i] - v[k]).norm());
  }
  json info = {{"diameter", diameter * 1e3},
               {"min_x", lo.x()},
               {"min_y", lo.y()},
               {"min_z", lo.z()},
               {"size_x", hi.x() - lo.x()},
               {"size_y", hi.y() - lo.y()},
               {"size_z", hi.z() - lo.z()}};
  if (model.symmetric_about_axis) {
    info["symmetries_continuous"] = json::array({{{"axis", {0, 0, 1}}, {"offset", {0, 0, 0}}}});
  }
  return info;
}

class BopWriter : public DatasetWriter {
 public:
  BopWriter(const fs::path& dir, const DatasetModel& model)
      : dir_(dir), scene_(dir / "train" / "000000") {
    for (const char* sub : {"rgb", "depth", "mask", "mask_visib"}) MakeDirs(scene_ / sub);
    MakeDirs(dir_ / "models");
    WritePly(model.mesh, dir_ / "models" / "obj_000001.ply");
    WriteJsonFile((dir_ / "models" / "models_info.json").string(), {{"1", ModelInfo(model)}});
  }
  void Add(const LabelledImage& image) override {
    const std::string id = std::to_string(count_);
    const std::string stem = Numbered(count_, "");
    if (count_ == 0) camera_ = image.camera;
    WriteRgb(scene_ / "rgb" / (stem + ".png"), image.rgb);
    WriteImageFile((scene_ / "depth" / (stem + ".png")).string(), image.depth);
    const CameraIntrinsics& k = image.camera.intrinsics;
    const Eigen::Isometry3d X_CW = image.camera.X_WC.inverse();
    cameras_[id] = {{"cam_K", {k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0}},
                    {"depth_scale", image.camera.depth_scale * 1e3},
                    {"cam_R_w2c", RowMajor(X_CW.linear())},
                    {"cam_t_w2c",
                     std::vector<double>{1e3 * X_CW.translation().x(), 1e3 * X_CW.translation().y(),
                                         1e3 * X_CW.translation().z()}}};
    json gt = json::array(), info = json::array();
    for (size_t i = 0; i < image.parts.size(); ++i) {
      const LabelledPart& p = image.parts[i];
      const Eigen::Vector3d t = 1e3 * p.X_CP.translation();
      gt.push_back({{"cam_R_m2c", RowMajor(p.X_CP.linear())},
                    {"cam_t_m2c", {t.x(), t.y(), t.z()}},
                    {"obj_id", p.obj_id}});
      const std::array<double, 4> none{-1, -1, -1, -1};
      info.push_back({{"bbox_obj", p.box_obj.empty() ? none : Xywh(p.box_obj)},
                      {"bbox_visib", p.box_visib.empty() ? none : Xywh(p.box_visib)},
                      {"px_count_all", p.PixelsAll()},
                      {"px_count_valid", p.px_count_valid},
                      {"px_count_visib", p.PixelsVisible()},
                      {"visib_fract", p.VisibleFraction()}});
      const std::string mask_name = stem + "_" + Numbered(static_cast<int>(i), ".png");
      WriteImageFile((scene_ / "mask" / mask_name).string(),
                     FullMask(p.box_obj, p.mask_obj, image.rgb.size()));
      WriteImageFile((scene_ / "mask_visib" / mask_name).string(),
                     FullMask(p.box_visib, p.mask_visib, image.rgb.size()));
    }
    gts_[id] = gt;
    infos_[id] = info;
    ++count_;
  }
  void Finish() override {
    const CameraIntrinsics& k = camera_.intrinsics;
    WriteJsonFile((dir_ / "camera.json").string(), {{"cx", k.cx},
                                                    {"cy", k.cy},
                                                    {"depth_scale", camera_.depth_scale * 1e3},
                                                    {"fx", k.fx},
                                                    {"fy", k.fy},
                                                    {"height", k.height},
                                                    {"width", k.width}});
    WriteJsonFile((scene_ / "scene_camera.json").string(), cameras_);
    WriteJsonFile((scene_ / "scene_gt.json").string(), gts_);
    WriteJsonFile((scene_ / "scene_gt_info.json").string(), infos_);
  }

 private:
  fs::path dir_, scene_;
  int count_ = 0;
  CameraInfo camera_;
  json cameras_ = json::object(), gts_ = json::object(), infos_ = json::object();
};

}  // namespace

std::unique_ptr<DatasetWriter> MakeBopWriter(const fs::path& dir, const DatasetModel& model) {
  return std::make_unique<BopWriter>(dir, model);
}

std::vector<LabelledImage> ReadBop(const fs::path& dir) {
  const fs::path scene = dir / "train" / "000000";
  const json cameras = ReadJsonFile((scene / "scene_camera.json").string());
  const json gts = ReadJsonFile((scene / "scene_gt.json").string());
  const json infos = ReadJsonFile((scene / "scene_gt_info.json").string());
  std::vector<LabelledImage> out;
  try {
    for (int i = 0; cameras.contains(std::to_string(i)); ++i) {
      const std::string id = std::to_string(i), stem = Numbered(i, "");
      const json& c = cameras.at(id);
      LabelledImage image;
      image.rgb = ReadRgb(scene / "rgb" / (stem + ".png"));
      image.depth = ReadImageFile((scene / "depth" / (stem + ".png")).string(), cv::IMREAD_ANYDEPTH,
                                  CV_16UC1, "a 16-bit single-channel image");
      const std::vector<double> K = c.at("cam_K").get<std::vector<double>>();
      if (K.size() != 9)
        throw InputError((scene / "scene_camera.json").string(), 0, id + ".cam_K",
                         "expected 9 numbers");
      image.camera.intrinsics = {image.rgb.cols, image.rgb.rows, K[0], K[4], K[2], K[5]};
      image.camera.depth_scale = c.at("depth_scale").get<double>() * 1e-3;
      Eigen::Isometry3d X_CW = Eigen::Isometry3d::Identity();
      X_CW.linear() = Matrix3(c.at("cam_R_w2c"), "scene_camera.json");
      X_CW.translation() = 1e-3 * Vector3(c.at("cam_t_w2c"), "scene_camera.json");
      image.camera.X_WC = X_CW.inverse();
      const json& gt = gts.at(id);
      const json& info = infos.at(id);
      if (gt.size() != info.size())
        throw InputError((scene / "scene_gt_info.json").string(), 0, id,
                         "disagrees with scene_gt.json");
      for (size_t k = 0; k < gt.size(); ++k) {
        LabelledPart p;
        p.obj_id = gt[k].at("obj_id").get<int>();
        p.X_CP.linear() = Matrix3(gt[k].at("cam_R_m2c"), "scene_gt.json");
        p.X_CP.translation() = 1e-3 * Vector3(gt[k].at("cam_t_m2c"), "scene_gt.json");
        p.px_count_valid = info[k].at("px_count_valid").get<int>();
        const std::string mask_name = stem + "_" + Numbered(static_cast<int>(k), ".png");
        CropMask(ReadMask(scene / "mask" / mask_name), &p.box_obj, &p.mask_obj);
        CropMask(ReadMask(scene / "mask_visib" / mask_name), &p.box_visib, &p.mask_visib);
        if (p.box_obj != RectOf(info[k].at("bbox_obj"), "scene_gt_info.json") ||
            p.box_visib != RectOf(info[k].at("bbox_visib"), "scene_gt_info.json")) {
          throw InputError((scene / "scene_gt_info.json").string(), 0, id + ".bbox",
                           "disagrees with the masks");
        }
        image.parts.push_back(p);
      }
      out.push_back(std::move(image));
    }
  } catch (const json::exception& e) {
    throw InputError(scene.string(), 0, "", std::string("not a BOP scene: ") + e.what());
  }
  return out;
}

}  // namespace traytwin::io::dataset_files

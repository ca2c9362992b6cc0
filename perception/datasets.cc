#include "perception/datasets.h"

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
#include "common/output_file.h"
#include "common/units.h"
#include "perception/frame.h"
#include "perception/json_io.h"

namespace traytwin::perception {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr const char* kClassName = "part";

std::string Numbered(int i, const char* ext, int digits = 6) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%0*d%s", digits, i, ext);
  return buf;
}

void MakeDirs(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) {
    throw InputError(dir.string(), 0, "", "cannot create the folder: " + ec.message());
  }
}

void WriteRgb(const fs::path& path, const cv::Mat& rgb) {
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  WriteImageFile(path.string(), bgr);
}

cv::Mat ReadRgb(const fs::path& path) {
  cv::Mat rgb;
  cv::cvtColor(ReadImageFile(path.string(), cv::IMREAD_COLOR, CV_8UC3, "an 8-bit colour image"),
               rgb, cv::COLOR_BGR2RGB);
  return rgb;
}

cv::Mat ReadMask(const fs::path& path) {
  return ReadImageFile(path.string(), cv::IMREAD_GRAYSCALE, CV_8UC1, "an 8-bit mask");
}

/// The part's mask over the whole image.
cv::Mat FullMask(const cv::Rect& box, const cv::Mat& mask, cv::Size size) {
  cv::Mat full(size, CV_8UC1, cv::Scalar(0));
  if (!box.empty()) mask.copyTo(full(box));
  return full;
}

/// Box and crop of the non-zero pixels of a full-image mask.
void CropMask(const cv::Mat& full, cv::Rect* box, cv::Mat* mask) {
  *box = cv::boundingRect(full);
  *mask = box->empty() ? cv::Mat() : cv::Mat(full(*box) != 0);
}

std::array<double, 4> Xywh(const cv::Rect& r) {
  return {double(r.x), double(r.y), double(r.width), double(r.height)};
}

cv::Rect RectOf(const json& xywh, const std::string& where) {
  if (!xywh.is_array() || xywh.size() != 4)
    throw InputError(where, 0, "bbox", "expected [x, y, w, h]");
  const double x = xywh[0], y = xywh[1], w = xywh[2], h = xywh[3];
  if (w <= 0 || h <= 0) return {};
  return cv::Rect(std::lround(x), std::lround(y), std::lround(w), std::lround(h));
}

std::vector<double> RowMajor(const Eigen::Matrix3d& R) {
  std::vector<double> v;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) v.push_back(R(r, c));
  return v;
}

Eigen::Matrix3d Matrix3(const json& v, const std::string& where) {
  if (!v.is_array() || v.size() != 9)
    throw InputError(where, 0, "", "expected 9 numbers (row-major 3x3)");
  Eigen::Matrix3d R;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R(r, c) = v[3 * r + c].get<double>();
  return R;
}

Eigen::Vector3d Vector3(const json& v, const std::string& where) {
  if (!v.is_array() || v.size() != 3) throw InputError(where, 0, "", "expected 3 numbers");
  return {v[0].get<double>(), v[1].get<double>(), v[2].get<double>()};
}

// ---------------------------------------------------------------------------------- VOC

/// The text of each <tag>...</tag> in `xml`, in order (LabelImg's files are this regular).
std::vector<std::string> Elements(const std::string& xml, const std::string& tag) {
  std::vector<std::string> out;
  const std::string open = "<" + tag + ">", close = "</" + tag + ">";
  for (size_t at = xml.find(open); at != std::string::npos; at = xml.find(open, at)) {
    const size_t begin = at + open.size();
    const size_t end = xml.find(close, begin);
    if (end == std::string::npos) break;
    out.push_back(xml.substr(begin, end - begin));
    at = end + close.size();
  }
  return out;
}

int IntElement(const std::string& xml, const std::string& tag, const std::string& file) {
  const std::vector<std::string> e = Elements(xml, tag);
  if (e.empty()) throw InputError(file, 0, tag, "missing");
  try {
    return static_cast<int>(std::lround(std::stod(e[0])));
  } catch (const std::exception&) {
    throw InputError(file, 0, tag, "'" + e[0] + "' is not a number");
  }
}

class VocWriter : public DatasetWriter {
 public:
  explicit VocWriter(const fs::path& dir) : dir_(dir) {
    for (const char* sub : {"JPEGImages", "Annotations", "ImageSets/Main"}) MakeDirs(dir_ / sub);
  }
  void Add(const LabelledImage& image) override {
    const std::string stem = Numbered(count_, "");
    WriteRgb(dir_ / "JPEGImages" / (stem + ".png"), image.rgb);
    std::ostringstream x;
    x << "<annotation>\n"
      << "\t<folder>JPEGImages</folder>\n"
      << "\t<filename>" << stem << ".png</filename>\n"
      << "\t<source>\n\t\t<database>traytwin</database>\n\t</source>\n"
      << "\t<size>\n\t\t<width>" << image.rgb.cols << "</width>\n\t\t<height>" << image.rgb.rows
      << "</height>\n\t\t<depth>3</depth>\n\t</size>\n"
      << "\t<segmented>0</segmented>\n";
    for (const LabelledPart& p : image.parts) {
      if (p.box_visib.empty()) continue;
      const cv::Rect& b = p.box_visib;
      const bool truncated =
          b.x == 0 || b.y == 0 || b.br().x == image.rgb.cols || b.br().y == image.rgb.rows;
      // VOC's corners are 1-based and inclusive
      x << "\t<object>\n\t\t<name>" << kClassName << "</name>\n\t\t<pose>Unspecified</pose>\n"
        << "\t\t<truncated>" << truncated << "</truncated>\n"
        << "\t\t<difficult>" << (p.VisibleFraction() < 0.25) << "</difficult>\n"
        << "\t\t<bndbox>\n\t\t\t<xmin>" << b.x + 1 << "</xmin>\n\t\t\t<ymin>" << b.y + 1
        << "</ymin>\n\t\t\t<xmax>" << b.x + b.width << "</xmax>\n\t\t\t<ymax>" << b.y + b.height
        << "</ymax>\n\t\t</bndbox>\n\t</object>\n";
    }
    x << "</annotation>\n";
    WriteOutputFile((dir_ / "Annotations" / (stem + ".xml")).string(), x.str());
    list_ << stem << "\n";
    ++count_;
  }
  void Finish() override {
    WriteOutputFile((dir_ / "ImageSets/Main/default.txt").string(), list_.str());
  }

 private:
  fs::path dir_;
  int count_ = 0;
  std::ostringstream list_;
};

std::vector<LabelledImage> ReadVoc(const fs::path& dir) {
  const fs::path list = dir / "ImageSets/Main/default.txt";
  std::ifstream in(list);
  if (!in) throw InputError(list.string(), 0, "", "no such file (not a traytwin VOC export?)");
  std::vector<LabelledImage> out;
  for (std::string stem; std::getline(in, stem);) {
    if (stem.empty()) continue;
    const fs::path file = dir / "Annotations" / (stem + ".xml");
    std::ifstream xf(file);
    if (!xf) throw InputError(file.string(), 0, "", "no such file");
    std::stringstream ss;
    ss << xf.rdbuf();
    const std::string xml = ss.str();
    LabelledImage image;
    const std::vector<std::string> names = Elements(xml, "filename");
    if (names.empty()) throw InputError(file.string(), 0, "filename", "missing");
    image.rgb = ReadRgb(dir / "JPEGImages" / names[0]);
    if (image.rgb.cols != IntElement(xml, "width", file.string()) ||
        image.rgb.rows != IntElement(xml, "height", file.string())) {
      throw InputError(file.string(), 0, "size", "disagrees with the image");
    }
    for (const std::string& object : Elements(xml, "object")) {
      LabelledPart p;
      const int x0 = IntElement(object, "xmin", file.string()),
                y0 = IntElement(object, "ymin", file.string());
      const int x1 = IntElement(object, "xmax", file.string()),
                y1 = IntElement(object, "ymax", file.string());
      p.box_visib = cv::Rect(x0 - 1, y0 - 1, x1 - x0 + 1, y1 - y0 + 1);
      image.parts.push_back(p);
    }
    out.push_back(std::move(image));
  }
  return out;
}

// --------------------------------------------------------------------------------- COCO

class CocoWriter : public DatasetWriter {
 public:
  explicit CocoWriter(const fs::path& dir) : dir_(dir) {
    MakeDirs(dir_ / "images");
    images_ = json::array();
    annotations_ = json::array();
  }
  void Add(const LabelledImage& image) override {
    const std::string file = "images/" + Numbered(count_, ".png");
    WriteRgb(dir_ / file, image.rgb);
    const int image_id = count_ + 1;
    images_.push_back({{"id", image_id},
                       {"file_name", file},
                       {"width", image.rgb.cols},
                       {"height", image.rgb.rows}});
    for (const LabelledPart& p : image.parts) {
      if (p.box_visib.empty()) continue;
      const cv::Mat full = FullMask(p.box_visib, p.mask_visib, image.rgb.size());
      annotations_.push_back(
          {{"id", ++annotation_id_},
           {"image_id", image_id},
           {"category_id", p.obj_id},
           {"bbox", Xywh(p.box_visib)},
           {"area", p.PixelsVisible()},
           {"iscrowd", 0},
           {"segmentation",
            {{"size", {image.rgb.rows, image.rgb.cols}}, {"counts", EncodeRle(full)}}}});
    }
    ++count_;
  }
  void Finish() override {
    json j;
    j["info"] = {{"description", "traytwin rendered charging-tray frames"}, {"version", "1.0"}};
    j["licenses"] = json::array();
    j["images"] = images_;
    j["annotations"] = annotations_;
    j["categories"] =
        json::array({{{"id", 1}, {"name", kClassName}, {"supercategory", kClassName}}});
    WriteOutputFile((dir_ / "annotations.json").string(), j.dump());
  }

 private:
  fs::path dir_;
  int count_ = 0, annotation_id_ = 0;
  json images_, annotations_;
};

std::vector<LabelledImage> ReadCoco(const fs::path& dir) {
  const fs::path file = dir / "annotations.json";
  const json j = ReadJsonFile(file.string());
  std::map<int, size_t> index;
  std::vector<LabelledImage> out;
  try {
    for (const json& im : j.at("images")) {
      LabelledImage image;
      image.rgb = ReadRgb(dir / im.at("file_name").get<std::string>());
      if (image.rgb.cols != im.at("width").get<int>() ||
          image.rgb.rows != im.at("height").get<int>()) {
        throw InputError(file.string(), 0, "images.width",
                         "disagrees with " + im.at("file_name").get<std::string>());
      }
      index[im.at("id").get<int>()] = out.size();
      out.push_back(std::move(image));
    }
    for (const json& a : j.at("annotations")) {
      const auto it = index.find(a.at("image_id").get<int>());
      if (it == index.end())
        throw InputError(file.string(), 0, "annotations.image_id", "names no image");
      LabelledImage& image = out[it->second];
      LabelledPart p;
      p.obj_id = a.at("category_id").get<int>();
      p.box_visib = RectOf(a.at("bbox"), file.string());
      const json& seg = a.at("segmentation");
      if (seg.is_object()) {
        const cv::Mat full = DecodeRle(seg.at("counts").get<std::vector<int>>(),
                                       seg.at("size")[0].get<int>(), seg.at("size")[1].get<int>());
        cv::Rect box;
        CropMask(full, &box, &p.mask_visib);
        if (box != p.box_visib)
          throw InputError(file.string(), 0, "annotations.bbox", "disagrees with the mask");
      }
      image.parts.push_back(p);
    }
  } catch (const json::exception& e) {
    throw InputError(file.string(), 0, "", std::string("not a COCO annotation file: ") + e.what());
  }
  return out;
}

// ---------------------------------------------------------------------------------- BOP

void WritePly(const TriangleMesh& mesh, const fs::path& path) {
  std::ostringstream o;
  o << "ply\nformat ascii 1.0\ncomment traytwin part model, millimetres\n"
    << "element vertex " << mesh.vertices.size()
    << "\nproperty float x\nproperty float y\nproperty float z\n"
    << "element face " << mesh.faces.size()
    << "\nproperty list uchar int vertex_indices\nend_header\n";
  char buf[96];
  for (const Eigen::Vector3d& v : mesh.vertices) {
    std::snprintf(buf, sizeof buf, "%.6f %.6f %.6f\n", 1e3 * v.x(), 1e3 * v.y(), 1e3 * v.z());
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

// ----------------------------------------------------------------------- augmentation

/// Turns a mask crop with the full-image affine map M; returns the new box and crop.
void WarpMask(const cv::Rect& box, const cv::Mat& mask, const cv::Matx23d& M, cv::Size size,
              cv::Rect* out_box, cv::Mat* out_mask) {
  *out_box = {};
  *out_mask = cv::Mat();
  if (box.empty()) return;
  std::vector<cv::Point2f> corners{{float(box.x), float(box.y)},
                                   {float(box.br().x), float(box.y)},
                                   {float(box.x), float(box.br().y)},
                                   {float(box.br().x), float(box.br().y)}};
  cv::transform(corners, corners, M);
  cv::Rect dst = cv::boundingRect(corners);
  dst.x -= 1;
  dst.y -= 1;
  dst.width += 2;
  dst.height += 2;
  // crop coordinates on both sides: p_dst = M (p_src + tl) - dst.tl
  cv::Matx23d Mc = M;
  Mc(0, 2) = M(0, 0) * box.x + M(0, 1) * box.y + M(0, 2) - dst.x;
  Mc(1, 2) = M(1, 0) * box.x + M(1, 1) * box.y + M(1, 2) - dst.y;
  cv::Mat warped;
  cv::warpAffine(mask, warped, Mc, dst.size(), cv::INTER_NEAREST, cv::BORDER_CONSTANT,
                 cv::Scalar(0));
  const cv::Rect inside = dst & cv::Rect(0, 0, size.width, size.height);
  if (inside.empty()) return;
  cv::Mat full_crop = warped(inside - dst.tl());
  const cv::Rect local = cv::boundingRect(full_crop);
  if (local.empty()) return;
  *out_box = local + inside.tl();
  *out_mask = full_crop(local) != 0;
}

void JitterColour(cv::Mat* rgb, const AugmentOptions& o, Rng& rng) {
  const double hue = rng.Uniform(-o.hue, o.hue) * 360.0;
  const double saturation = 1.0 + rng.Uniform(-o.saturation, o.saturation);
  const double brightness = 1.0 + rng.Uniform(-o.brightness, o.brightness);
  const double contrast = 1.0 + rng.Uniform(-o.contrast, o.contrast);
  cv::Mat f, hsv;
  rgb->convertTo(f, CV_32FC3, 1.0 / 255);
  cv::cvtColor(f, hsv, cv::COLOR_RGB2HSV);  // H in degrees, S and V in 0-1
  std::vector<cv::Mat> ch;
  cv::split(hsv, ch);
  ch[0] += hue;
  cv::Mat wrap = ch[0] >= 360;
  cv::subtract(ch[0], 360, ch[0], wrap);
  wrap = ch[0] < 0;
  cv::add(ch[0], 360, ch[0], wrap);
  ch[1] = cv::min(ch[1] * saturation, 1.0);
  cv::merge(ch, hsv);
  cv::cvtColor(hsv, f, cv::COLOR_HSV2RGB);
  // (x - mean) * contrast + mean * brightness, about the mean grey level
  const cv::Scalar m = cv::mean(f);
  const double mean = (m[0] + m[1] + m[2]) / 3;
  f.convertTo(*rgb, CV_8UC3, 255.0 * contrast, 255.0 * mean * (brightness - contrast));
}

}  // namespace

DatasetFormat ParseDatasetFormat(const std::string& name, const std::string& key) {
  if (name == "voc") return DatasetFormat::kVoc;
  if (name == "coco") return DatasetFormat::kCoco;
  if (name == "bop") return DatasetFormat::kBop;
  throw InputError("", 0, key, "'" + name + "' is not one of: voc, coco, bop");
}

const char* DatasetFormatName(DatasetFormat format) {
  switch (format) {
    case DatasetFormat::kVoc:
      return "voc";
    case DatasetFormat::kCoco:
      return "coco";
    case DatasetFormat::kBop:
      return "bop";
  }
  return "?";
}

int LabelledPart::PixelsAll() const { return mask_obj.empty() ? 0 : cv::countNonZero(mask_obj); }
int LabelledPart::PixelsVisible() const {
  return mask_visib.empty() ? 0 : cv::countNonZero(mask_visib);
}
double LabelledPart::VisibleFraction() const {
  const int all = PixelsAll();
  return all > 0 ? std::min(1.0, double(PixelsVisible()) / all) : 0.0;
}

TriangleMesh CylinderMesh(double radius, double length, int segments) {
  TriangleMesh m;
  const double h = 0.5 * length;
  m.vertices.push_back({0, 0, -h});
  m.vertices.push_back({0, 0, h});
  for (int i = 0; i < segments; ++i) {
    const double a = 2 * kPi * i / segments;
    m.vertices.push_back({radius * std::cos(a), radius * std::sin(a), -h});
    m.vertices.push_back({radius * std::cos(a), radius * std::sin(a), h});
  }
  for (int i = 0; i < segments; ++i) {
    const int b0 = 2 + 2 * i, t0 = b0 + 1, b1 = 2 + 2 * ((i + 1) % segments), t1 = b1 + 1;
    m.faces.push_back({0, b1, b0});  // bottom cap, facing -z
    m.faces.push_back({1, t0, t1});  // top cap
    m.faces.push_back({b0, b1, t1});
    m.faces.push_back({b0, t1, t0});
  }
  return m;
}

std::unique_ptr<DatasetWriter> MakeDatasetWriter(DatasetFormat format, const std::string& dir,
                                                 const DatasetModel& model) {
  switch (format) {
    case DatasetFormat::kVoc:
      return std::make_unique<VocWriter>(dir);
    case DatasetFormat::kCoco:
      return std::make_unique<CocoWriter>(dir);
    case DatasetFormat::kBop:
      return std::make_unique<BopWriter>(dir, model);
  }
  return nullptr;
}

std::vector<LabelledImage> ReadDataset(DatasetFormat format, const std::string& dir) {
  switch (format) {
    case DatasetFormat::kVoc:
      return ReadVoc(dir);
    case DatasetFormat::kCoco:
      return ReadCoco(dir);
    case DatasetFormat::kBop:
      return ReadBop(dir);
  }
  return {};
}

LabelledImage Augment(const LabelledImage& image, const AugmentOptions& options, Rng& rng) {
  const CameraIntrinsics& k = image.camera.intrinsics;
  if (std::fabs(k.fx - k.fy) > 1e-6 * k.fx) {
    throw InputError("", 0, "augment", "rotation needs square pixels (fx = fy)");
  }
  const double angle = rng.Uniform(-options.max_rotation, options.max_rotation);
  // p' = c + R (p - c): the camera turned about its optical axis by -angle
  const cv::Matx23d M =
      cv::getRotationMatrix2D(cv::Point2f(float(k.cx), float(k.cy)), angle * 180 / kPi, 1.0);
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  R << M(0, 0), M(0, 1), 0, M(1, 0), M(1, 1), 0, 0, 0, 1;
  LabelledImage out;
  out.camera = image.camera;
  Eigen::Isometry3d X_CnewC = Eigen::Isometry3d::Identity();
  X_CnewC.linear() = R;
  out.camera.X_WC = image.camera.X_WC * X_CnewC.inverse();
  cv::warpAffine(image.rgb, out.rgb, M, image.rgb.size(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  if (!image.depth.empty()) {
    cv::warpAffine(image.depth, out.depth, M, image.depth.size(), cv::INTER_NEAREST,
                   cv::BORDER_CONSTANT, cv::Scalar(0));
  }
  for (const LabelledPart& p : image.parts) {
    LabelledPart q;
    q.obj_id = p.obj_id;
    q.X_CP = X_CnewC * p.X_CP;
    WarpMask(p.box_visib, p.mask_visib, M, image.rgb.size(), &q.box_visib, &q.mask_visib);
    WarpMask(p.box_obj, p.mask_obj, M, image.rgb.size(), &q.box_obj, &q.mask_obj);
    q.px_count_valid = ValidDepthPixels(q.box_obj, q.mask_obj, out.depth);
    out.parts.push_back(std::move(q));
  }
  JitterColour(&out.rgb, options, rng);
  return out;
}

int ValidDepthPixels(const cv::Rect& box, const cv::Mat& mask, const cv::Mat& depth) {
  if (box.empty() || depth.empty()) return 0;
  return cv::countNonZero(mask & (depth(box) > 0));
}

std::vector<int> EncodeRle(const cv::Mat& mask) {
  cv::Mat t;
  cv::transpose(mask, t);  // column-major order is the transpose's row-major order
  std::vector<int> counts;
  bool on = false;
  int run = 0;
  for (int r = 0; r < t.rows; ++r) {
    const uint8_t* row = t.ptr<uint8_t>(r);
    for (int c = 0; c < t.cols; ++c) {
      if ((row[c] != 0) != on) {
        counts.push_back(run);
        run = 0;
        on = !on;
      }
      ++run;
    }
  }
  counts.push_back(run);
  return counts;
}

cv::Mat DecodeRle(const std::vector<int>& counts, int height, int width) {
  cv::Mat t(width, height, CV_8UC1, cv::Scalar(0));
  size_t at = 0;
  const size_t total = t.total();
  for (size_t i = 0; i < counts.size(); ++i) {
    if (counts[i] < 0 || at + counts[i] > total)
      throw InputError("", 0, "segmentation.counts", "runs exceed the image");
    if (i % 2 == 1) std::fill_n(t.data + at, counts[i], uint8_t(255));
    at += counts[i];
  }
  if (at != total) throw InputError("", 0, "segmentation.counts", "runs do not cover the image");
  cv::Mat mask;
  cv::transpose(t, mask);
  return mask;
}

}  // namespace traytwin::perception

// COCO: one JSON of images, categories and annotations, masks as RLE.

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
namespace {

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

}  // namespace

std::unique_ptr<DatasetWriter> MakeCocoWriter(const fs::path& dir) {
  return std::make_unique<CocoWriter>(dir);
}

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

}  // namespace traytwin::io::dataset_files

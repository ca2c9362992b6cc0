// Pascal VOC: LabelImg's XML annotations and the image list.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <sstream>

#include "common/errors.h"
#include "common/json_io.h"
#include "common/output_file.h"
#include "common/units.h"
#include "io/dataset_files.h"
#include "io/frame_io.h"

namespace traytwin::io::dataset_files {
namespace {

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
  VocWriter(const fs::path& dir, const VocSplit& split) : dir_(dir), split_(split) {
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
    const int in_run = count_ % (split_.train + split_.val + split_.test);
    const int set = in_run < split_.train ? 0 : in_run < split_.train + split_.val ? 1 : 2;
    lists_[set] << stem << "\n";
    if (set < 2) lists_[3] << stem << "\n";
    ++count_;
  }
  void Finish() override {
    const char* names[4] = {"train", "val", "test", "trainval"};
    for (int k = 0; k < 4; ++k) {
      WriteOutputFile((dir_ / "ImageSets/Main" / (std::string(names[k]) + ".txt")).string(),
                      lists_[k].str());
    }
  }

 private:
  fs::path dir_;
  VocSplit split_;
  int count_ = 0;
  std::ostringstream lists_[4];  // train, val, test, trainval
};

}  // namespace

std::unique_ptr<DatasetWriter> MakeVocWriter(const fs::path& dir, const VocSplit& split) {
  return std::make_unique<VocWriter>(dir, split);
}

std::vector<LabelledImage> ReadVoc(const fs::path& dir) {
  // every image: trainval's and test's, in the order of their numbers
  std::set<std::string> stems;
  for (const char* name : {"trainval.txt", "test.txt"}) {
    const fs::path list = dir / "ImageSets/Main" / name;
    std::ifstream in(list);
    if (!in) throw InputError(list.string(), 0, "", "no such file (not a traytwin VOC export?)");
    for (std::string stem; std::getline(in, stem);)
      if (!stem.empty()) stems.insert(stem);
  }
  std::vector<LabelledImage> out;
  for (const std::string& stem : stems) {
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

}  // namespace traytwin::io::dataset_files

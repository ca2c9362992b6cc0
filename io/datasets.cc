#include "io/datasets.h"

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

namespace traytwin::io {

using perception::CameraIntrinsics;

namespace {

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

VocSplit ParseVocSplit(const std::string& text, const std::string& key) {
  std::vector<std::string> fields(1);
  for (char c : text) {
    if (c == ':')
      fields.emplace_back();
    else
      fields.back() += c;
  }
  auto count = [](const std::string& f, int lowest) {
    const bool digits = !f.empty() && f.size() <= 4 && f.find_first_not_of("0123456789") == f.npos;
    const int n = digits ? std::stoi(f) : -1;
    return n >= lowest && n <= 1000 ? n : -1;
  };
  VocSplit split;
  if (fields.size() == 3) split = {count(fields[0], 1), count(fields[1], 0), count(fields[2], 0)};
  if (fields.size() != 3 || split.train < 0 || split.val < 0 || split.test < 0) {
    throw InputError("", 0, key,
                     "'" + text +
                         "' is not TRAIN:VAL:TEST (three whole numbers, train 1-1000, val and "
                         "test 0-1000; e.g. 8:1:1)");
  }
  return split;
}

std::unique_ptr<DatasetWriter> MakeDatasetWriter(DatasetFormat format, const std::string& dir,
                                                 const DatasetModel& model, const VocSplit& split) {
  switch (format) {
    case DatasetFormat::kVoc:
      return dataset_files::MakeVocWriter(dir, split);
    case DatasetFormat::kCoco:
      return dataset_files::MakeCocoWriter(dir);
    case DatasetFormat::kBop:
      return dataset_files::MakeBopWriter(dir, model);
  }
  return nullptr;
}

std::vector<LabelledImage> ReadDataset(DatasetFormat format, const std::string& dir) {
  switch (format) {
    case DatasetFormat::kVoc:
      return dataset_files::ReadVoc(dir);
    case DatasetFormat::kCoco:
      return dataset_files::ReadCoco(dir);
    case DatasetFormat::kBop:
      return dataset_files::ReadBop(dir);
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

}  // namespace traytwin::io

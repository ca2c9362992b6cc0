#include "io/dataset_files.h"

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
#include "io/frame_io.h"

namespace traytwin::io::dataset_files {

std::string Numbered(int i, const char* ext, int digits) {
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

cv::Mat FullMask(const cv::Rect& box, const cv::Mat& mask, cv::Size size) {
  cv::Mat full(size, CV_8UC1, cv::Scalar(0));
  if (!box.empty()) mask.copyTo(full(box));
  return full;
}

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

}  // namespace traytwin::io::dataset_files

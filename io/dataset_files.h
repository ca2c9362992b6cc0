#pragma once
/// What the dataset formats' files share (datasets.h is the interface): the numbered names, the
/// image files, masks and boxes, the JSON matrices, and each format's writer and reader, one
/// format per file (dataset_voc.cc, dataset_coco.cc, dataset_bop.cc).

#include <Eigen/Core>
#include <array>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "io/datasets.h"

namespace traytwin::io::dataset_files {

namespace fs = std::filesystem;
using nlohmann::json;

/// The one class every format names.
inline constexpr const char* kClassName = "part";

/// `i` zero-padded to `digits`, then `ext`: "000012.png".
std::string Numbered(int i, const char* ext, int digits = 6);
/// Creates `dir` and its parents; InputError when it cannot.
void MakeDirs(const fs::path& dir);
void WriteRgb(const fs::path& path, const cv::Mat& rgb);
cv::Mat ReadRgb(const fs::path& path);
cv::Mat ReadMask(const fs::path& path);
/// The part's mask over the whole image.
cv::Mat FullMask(const cv::Rect& box, const cv::Mat& mask, cv::Size size);
/// Box and crop of the non-zero pixels of a full-image mask.
void CropMask(const cv::Mat& full, cv::Rect* box, cv::Mat* mask);
std::array<double, 4> Xywh(const cv::Rect& r);
/// A box from [x, y, w, h]; empty where w or h is not positive. InputError naming `where`.
cv::Rect RectOf(const json& xywh, const std::string& where);
std::vector<double> RowMajor(const Eigen::Matrix3d& R);
/// A row-major 3 x 3 matrix from 9 numbers; InputError naming `where` otherwise.
Eigen::Matrix3d Matrix3(const json& v, const std::string& where);
Eigen::Vector3d Vector3(const json& v, const std::string& where);

std::unique_ptr<DatasetWriter> MakeVocWriter(const fs::path& dir, const VocSplit& split);
std::vector<LabelledImage> ReadVoc(const fs::path& dir);
std::unique_ptr<DatasetWriter> MakeCocoWriter(const fs::path& dir);
std::vector<LabelledImage> ReadCoco(const fs::path& dir);
std::unique_ptr<DatasetWriter> MakeBopWriter(const fs::path& dir, const DatasetModel& model);
std::vector<LabelledImage> ReadBop(const fs::path& dir);

}  // namespace traytwin::io::dataset_files

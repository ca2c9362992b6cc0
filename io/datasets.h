#pragma once
/// Labelled images for training and scoring detectors and pose estimators elsewhere, in three
/// formats users' tools read:
///  - `voc`: Pascal VOC, as LabelImg writes it: JPEGImages/NNNNNN.png, Annotations/NNNNNN.xml
///    (one <object> with a <bndbox> per visible part, 1-based inclusive pixel corners),
///    ImageSets/Main/{train,val,trainval,test}.txt, the image sets the VOC devkit reads (VocSplit);
///  - `coco`: images/NNNNNN.png and annotations.json (COCO object detection: boxes [x, y, w, h]
///    in pixels, area, and each instance's visible mask as uncompressed RLE, column-major);
///  - `bop`: the BOP benchmark's layout: camera.json, models/ (models_info.json and
///    obj_000001.ply in millimetres with unit outward vertex normals), and one scene folder
///    train/000000/ with rgb/, depth/ (16-bit, millimetres = value * depth_scale), mask/ (whole
///    silhouettes), mask_visib/, scene_camera.json, scene_gt.json (model-to-camera poses,
///    millimetres) and scene_gt_info.json (boxes, pixel counts, visible fraction).
/// Every format is read back by the same module, for the round-trip tests and for tools that
/// want the labels in memory.

#include <Eigen/Geometry>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "common/mesh.h"
#include "common/rng.h"
#include "perception/camera.h"

namespace traytwin::io {

enum class DatasetFormat { kVoc, kCoco, kBop };

/// "voc", "coco" or "bop"; throws InputError naming `key` otherwise.
DatasetFormat ParseDatasetFormat(const std::string& name, const std::string& key = "--format");
const char* DatasetFormatName(DatasetFormat format);

struct LabelledPart {
  int obj_id = 1;  ///< the model (one part type: 1)
  /// Model (part) frame in the camera: origin at the middle of the axis, z along it.
  Eigen::Isometry3d X_CP = Eigen::Isometry3d::Identity();
  cv::Rect box_visib;      ///< visible pixels' box; empty when none shows
  cv::Mat mask_visib;      ///< CV_8UC1 over box_visib
  cv::Rect box_obj;        ///< whole silhouette's box, as if nothing hid the part
  cv::Mat mask_obj;        ///< CV_8UC1 over box_obj
  int px_count_valid = 0;  ///< silhouette pixels with a depth reading
  int PixelsAll() const;
  int PixelsVisible() const;
  double VisibleFraction() const;
};

struct LabelledImage {
  cv::Mat rgb;    ///< CV_8UC3, RGB order
  cv::Mat depth;  ///< CV_16UC1, metres = value * camera.depth_scale, 0 = none
  perception::CameraInfo camera;
  std::vector<LabelledPart> parts;
};

/// The part model written with BOP exports (vertices in metres, part frame) and the continuous
/// symmetry about its axis.
struct DatasetModel {
  TriangleMesh mesh;
  bool symmetric_about_axis = true;
};

/// How a VOC export splits its images among ImageSets/Main/train.txt, val.txt and test.txt
/// (trainval.txt lists train and val): in each run of train + val + test consecutive image
/// indices, the first `train` go to train, the next `val` to val, the last `test` to test, so
/// an image's set depends on its index only and every set spans the whole sequence.
struct VocSplit {
  int train = 8;  ///< images per run, >= 1
  int val = 1;    ///< >= 0
  int test = 1;   ///< >= 0
};

/// "TRAIN:VAL:TEST", e.g. "8:1:1"; throws InputError naming `key` unless three whole numbers,
/// train 1-1000, val and test 0-1000.
VocSplit ParseVocSplit(const std::string& text, const std::string& key = "--voc-split");

/// Writes images as they come; Finish() writes the files that index all of them. Images are
/// numbered from 0 in the order added.
class DatasetWriter {
 public:
  virtual ~DatasetWriter() = default;
  virtual void Add(const LabelledImage& image) = 0;
  virtual void Finish() = 0;
};

/// `dir` is created. `split`: VOC only. Throws InputError when it cannot be written.
std::unique_ptr<DatasetWriter> MakeDatasetWriter(DatasetFormat format, const std::string& dir,
                                                 const DatasetModel& model,
                                                 const VocSplit& split = {});

/// What a dataset holds, read back. Fields a format does not carry stay at their defaults:
/// VOC has boxes only; COCO boxes and visible masks; BOP everything but rgb-only frames.
std::vector<LabelledImage> ReadDataset(DatasetFormat format, const std::string& dir);

/// Augmentations of the paper (rotation, colour). The rotation turns the image about the
/// principal point, which is the camera turning about its optical axis: poses, depth and
/// masks turn with it, so every label stays exact.
struct AugmentOptions {
  double max_rotation = 0.5236;  ///< radians, uniform in [-max, max] (30 deg)
  double brightness = 0.25;      ///< relative, uniform in [-b, b]
  double contrast = 0.25;        ///< relative, uniform in [-c, c]
  double saturation = 0.3;       ///< relative, uniform in [-s, s]
  double hue = 0.03;             ///< of a full turn, uniform in [-h, h]
};

/// Silhouette pixels (`mask` over `box`) with a depth reading (BOP's px_count_valid).
int ValidDepthPixels(const cv::Rect& box, const cv::Mat& mask, const cv::Mat& depth);

/// One augmented copy drawn from `rng`. Needs square pixels (fx = fy).
LabelledImage Augment(const LabelledImage& image, const AugmentOptions& options, Rng& rng);

/// COCO's uncompressed run-length code of a CV_8UC1 image (column-major runs, starting with
/// the zeros), and back.
std::vector<int> EncodeRle(const cv::Mat& mask);
cv::Mat DecodeRle(const std::vector<int>& counts, int height, int width);

}  // namespace traytwin::io

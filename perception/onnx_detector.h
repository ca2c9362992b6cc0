#pragma once
/// A learned single-class SSD-style detector run through OpenCV's DNN module.
///
/// The network (scripts/train_detector.py builds and trains it) is fully convolutional and ends
/// in two maps over a grid of `stride`-pixel cells: `scores` [1, A, H, W], the probability that
/// anchor box a of the cell holds a part, and `boxes` [1, 4A, H, W], each anchor's offsets in
/// SSD's encoding: centre (dx, dy) in anchor sizes over variance[0], size as log(w / anchor w)
/// over variance[1]. Here the maps are decoded into boxes, thresholded and thinned by
/// non-maximum suppression. The model's description (input normalisation, stride, anchors,
/// variances) is the JSON file beside the .onnx file, with the same name.

#include <array>
#include <memory>
#include <optional>
#include <string>

#include "perception/detector.h"
#include "perception/options.h"

namespace traytwin::perception {

/// What the model's JSON says about decoding it.
struct OnnxModelInfo {
  std::string model_path, info_path;
  double input_scale = 1.0 / 127.5;  ///< the network sees (pixel - mean) * scale
  double input_mean = 127.5;         ///< per channel, RGB, 0-255
  int stride = 4;                    ///< pixels per output cell
  std::vector<cv::Size2d> anchors;   ///< pixels (width, height), one per anchor channel
  double centre_variance = 0.1, size_variance = 0.2;
  /// The first and last seed of the frames it was trained on, where the JSON says.
  std::optional<std::array<int, 2>> training_seeds;
};

/// Finds the model as given when absolute, else in the working folder, else in assets/.
/// Throws InputError naming the file when neither exists.
std::string FindModelFile(const std::string& path);

/// Reads the JSON beside `model_path`. Throws InputError naming file and key.
OnnxModelInfo ReadOnnxModelInfo(const std::string& model_path);

/// Loads the model. Throws InputError naming the file when it is missing, corrupt or not
/// loadable by OpenCV, or when its description is.
std::unique_ptr<Detector> MakeOnnxDetector(const OnnxDetectorOptions& options);

}  // namespace traytwin::perception

#include "perception/onnx_detector.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <mutex>
#include <opencv2/dnn.hpp>
#include <opencv2/imgproc.hpp>

#include "common/assets.h"
#include "common/errors.h"
#include "common/json_io.h"

namespace traytwin::perception {

namespace fs = std::filesystem;

namespace {

class OnnxDetector : public Detector {
 public:
  OnnxDetector(const OnnxDetectorOptions& options, const OnnxModelInfo& info, cv::dnn::Net net)
      : options_(options), info_(info), net_(std::move(net)) {}
  const char* name() const override { return "onnx"; }

  std::vector<Detection> Detect(const Frame& frame, const TrayPrior& /*tray*/) const override {
    const cv::Size input(options_.input_width, options_.input_height);
    const cv::Mat blob = cv::dnn::blobFromImage(frame.rgb, info_.input_scale, input,
                                                cv::Scalar::all(info_.input_mean), false, false);
    std::vector<cv::Mat> outputs;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      net_.setInput(blob);
      net_.forward(outputs, std::vector<cv::String>{"scores", "boxes"});
    }
    const cv::Mat& scores = outputs[0];
    const cv::Mat& deltas = outputs[1];
    const int anchors = static_cast<int>(info_.anchors.size());
    if (scores.dims != 4 || scores.size[1] != anchors || deltas.dims != 4 ||
        deltas.size[1] != 4 * anchors || scores.size[2] != deltas.size[2] ||
        scores.size[3] != deltas.size[3]) {
      throw InputError(info_.model_path, 0, "",
                       "the network's outputs do not match the anchors of " + info_.info_path);
    }
    const int rows = scores.size[2], cols = scores.size[3];
    const size_t plane = static_cast<size_t>(rows) * cols;
    const float* s = scores.ptr<float>();
    const float* b = deltas.ptr<float>();
    // back from network input pixels to the frame's
    const double sx = double(frame.rgb.cols) / input.width,
                 sy = double(frame.rgb.rows) / input.height;
    std::vector<cv::Rect> boxes;
    std::vector<float> kept_scores;
    for (int a = 0; a < anchors; ++a) {
      const cv::Size2d anchor = info_.anchors[a];
      const float* sa = s + a * plane;
      const float* ba = b + 4 * a * plane;
      for (size_t i = 0; i < plane; ++i) {
        if (sa[i] < options_.score_threshold) continue;
        const int x = static_cast<int>(i % cols), y = static_cast<int>(i / cols);
        // anchors sit at the cells' centres; pixel k spans [k, k + 1)
        const double cx = (x + 0.5) * info_.stride + ba[i] * info_.centre_variance * anchor.width;
        const double cy =
            (y + 0.5) * info_.stride + ba[plane + i] * info_.centre_variance * anchor.height;
        const double w =
            anchor.width * std::exp(std::min(4.0, ba[2 * plane + i] * info_.size_variance));
        const double h =
            anchor.height * std::exp(std::min(4.0, ba[3 * plane + i] * info_.size_variance));
        const int x0 = static_cast<int>(std::lround((cx - 0.5 * w) * sx));
        const int y0 = static_cast<int>(std::lround((cy - 0.5 * h) * sy));
        const int x1 = static_cast<int>(std::lround((cx + 0.5 * w) * sx));
        const int y1 = static_cast<int>(std::lround((cy + 0.5 * h) * sy));
        const cv::Rect box = cv::Rect(cv::Point(x0, y0), cv::Point(x1, y1)) &
                             cv::Rect(0, 0, frame.rgb.cols, frame.rgb.rows);
        if (box.empty()) continue;
        boxes.push_back(box);
        kept_scores.push_back(sa[i]);
      }
    }
    std::vector<int> keep;
    cv::dnn::NMSBoxes(boxes, kept_scores, static_cast<float>(options_.score_threshold),
                      static_cast<float>(options_.nms_threshold), keep, 1.0f,
                      options_.max_detections);
    std::vector<Detection> out;
    for (int k : keep) {
      Detection d;
      d.box = boxes[k];
      d.score = kept_scores[k];
      if (options_.mask_dark_threshold > 0) {
        cv::Mat grey;
        cv::cvtColor(frame.rgb(d.box), grey, cv::COLOR_RGB2GRAY);
        d.mask = DarkMask(grey);
      }
      out.push_back(d);
    }
    return out;
  }

  /// The largest connected set of dark pixels in a box: the part's outline for the
  /// silhouette refinement (the network gives boxes only). Empty when nothing is dark.
  cv::Mat DarkMask(const cv::Mat& grey) const {
    const cv::Mat dark = grey < options_.mask_dark_threshold * 255;
    cv::Mat labels, stats, centroids;
    const int n = cv::connectedComponentsWithStats(dark, labels, stats, centroids, 8, CV_32S);
    int best = 0;
    for (int i = 1; i < n; ++i) {
      if (!best || stats.at<int>(i, cv::CC_STAT_AREA) > stats.at<int>(best, cv::CC_STAT_AREA))
        best = i;
    }
    return best ? cv::Mat(labels == best) : cv::Mat();
  }

 private:
  OnnxDetectorOptions options_;
  OnnxModelInfo info_;
  mutable cv::dnn::Net net_;
  mutable std::mutex mutex_;
};

}  // namespace

std::string FindModelFile(const std::string& path) {
  const fs::path p(path);
  if (p.is_absolute() || fs::exists(p)) {
    if (!fs::exists(p)) throw InputError(path, 0, "perception.detector.onnx.model", "no such file");
    return path;
  }
  const fs::path shipped = fs::path(AssetsDir()) / p;
  if (fs::exists(shipped)) return shipped.string();
  throw InputError(path, 0, "perception.detector.onnx.model",
                   "no such file (looked in the working folder and in '" + AssetsDir() + "')");
}

OnnxModelInfo ReadOnnxModelInfo(const std::string& model_path) {
  OnnxModelInfo info;
  info.model_path = model_path;
  info.info_path = fs::path(model_path).replace_extension(".json").string();
  if (!fs::exists(info.info_path)) {
    throw InputError(info.info_path, 0, "",
                     "no such file: the description of " + model_path + " (anchors, input)");
  }
  const nlohmann::json j = ReadJsonFile(info.info_path);
  try {
    const nlohmann::json& d = j.at("decoding");
    info.input_scale = d.at("input_scale").get<double>();
    info.input_mean = d.at("input_mean").get<double>();
    info.stride = d.at("stride").get<int>();
    for (const auto& a : d.at("anchors_px"))
      info.anchors.emplace_back(a.at(0).get<double>(), a.at(1).get<double>());
    info.centre_variance = d.at("variances").at(0).get<double>();
    info.size_variance = d.at("variances").at(1).get<double>();
  } catch (const nlohmann::json::exception& e) {
    throw InputError(info.info_path, 0, "decoding",
                     std::string("missing or malformed: ") + e.what());
  }
  const nlohmann::json::json_pointer seeds_at("/training/seeds");
  const nlohmann::json seeds = j.contains(seeds_at) ? j.at(seeds_at) : nlohmann::json();
  if (seeds.is_array() && seeds.size() == 2 && seeds[0].is_number_integer() &&
      seeds[1].is_number_integer()) {
    info.training_seeds = std::array<int, 2>{seeds[0].get<int>(), seeds[1].get<int>()};
  }
  if (info.stride < 1 || info.anchors.empty()) {
    throw InputError(info.info_path, 0, "decoding", "needs a stride >= 1 and at least one anchor");
  }
  return info;
}

std::unique_ptr<Detector> MakeOnnxDetector(const OnnxDetectorOptions& options) {
  yaml::ThrowIfInvalid(options.Validate(), "OnnxDetectorOptions");
  const std::string path = FindModelFile(options.model);
  const OnnxModelInfo info = ReadOnnxModelInfo(path);
  if (options.input_width % info.stride || options.input_height % info.stride) {
    throw InputError(info.info_path, 0, "perception.detector.onnx.input_width",
                     "input " + std::to_string(options.input_width) + "x" +
                         std::to_string(options.input_height) +
                         " must be a multiple of the model's stride (" +
                         std::to_string(info.stride) + " pixels)");
  }
  cv::dnn::Net net;
  try {
    net = cv::dnn::readNetFromONNX(path);
  } catch (const cv::Exception& e) {
    throw InputError(path, 0, "",
                     std::string("not an ONNX model OpenCV's DNN module can load: ") + e.what());
  }
  if (net.empty()) throw InputError(path, 0, "", "not an ONNX model OpenCV's DNN module can load");
  net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  return std::make_unique<OnnxDetector>(options, info, std::move(net));
}

}  // namespace traytwin::perception

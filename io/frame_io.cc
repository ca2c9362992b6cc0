#include "io/frame_io.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/errors.h"
#include "common/input_checks.h"
#include "common/json_io.h"
#include "common/json_reader.h"
#include "common/output_file.h"

namespace traytwin::io {

using perception::CameraInfo;
using perception::CameraIntrinsics;
using perception::Frame;
using perception::kMaxFocalPx;
using perception::kMaxImageSide;
using perception::kMinFocalPx;

namespace fs = std::filesystem;

CameraInfo ReadCameraJson(const std::string& path) {
  return CameraFromJson(ReadJsonDocument(path), path);
}

CameraInfo CameraFromJson(const nlohmann::json& j, const std::string& name) {
  const JsonReader r(j, name);
  CameraInfo cam;
  CameraIntrinsics& k = cam.intrinsics;
  k.width = r.Int("width", 1, kMaxImageSide);
  k.height = r.Int("height", 1, kMaxImageSide);
  const Bounds focal{kMinFocalPx, kMaxFocalPx, "px"};
  k.fx = r.Number("fx", focal);
  k.fy = r.Number("fy", focal);
  // the principal point within half an image of the image
  k.cx = r.Number("cx", {-0.5 * k.width, 1.5 * k.width, "px"});
  k.cy = r.Number("cy", {-0.5 * k.height, 1.5 * k.height, "px"});
  cam.depth_scale = r.Number("depth_scale", {1e-6, 1, "m per depth unit"});
  cam.X_WC = r.Pose("X_WC");
  return cam;
}

void WriteCameraJson(const std::string& path, const CameraInfo& cam) {
  const CameraIntrinsics& k = cam.intrinsics;
  nlohmann::json j;
  j["width"] = k.width;
  j["height"] = k.height;
  j["fx"] = k.fx;
  j["fy"] = k.fy;
  j["cx"] = k.cx;
  j["cy"] = k.cy;
  j["depth_scale"] = cam.depth_scale;
  j["X_WC"] = PoseToJson(cam.X_WC);
  j["axes"] = "OpenCV: x right, y down, z forward; X_WC row-major, metres";
  WriteJsonFile(path, j);
}

namespace {

// A PNG file opens with its 8-byte signature and then the IHDR chunk: length 13, "IHDR", width
// and height (4 bytes each, big-endian), bit depth, colour type.
struct PngHeader {
  int64_t width = 0, height = 0;
  int bit_depth = 0,
      colour_type = 0;  ///< colour type 0: grey, 2: RGB, 3: palette, 4: grey + alpha, 6: RGBA
};

PngHeader ReadPngHeader(const std::string& path) {
  unsigned char b[26] = {};
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr)
    throw InputError(path, 0, "", std::string("cannot be opened: ") + std::strerror(errno));
  const size_t got = std::fread(b, 1, sizeof b, f);
  std::fclose(f);
  static const unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (got < sizeof b || std::memcmp(b, kSignature, 8) != 0 || std::memcmp(b + 12, "IHDR", 4) != 0) {
    throw InputError(path, 0, "", "is not a PNG image");
  }
  const auto be32 = [&](int at) {
    return int64_t{b[at]} << 24 | int64_t{b[at + 1]} << 16 | int64_t{b[at + 2]} << 8 |
           int64_t{b[at + 3]};
  };
  return {be32(16), be32(20), b[24], b[25]};
}

}  // namespace

cv::Mat ReadImageFile(const std::string& path, int flags, int type, const char* what,
                      std::optional<cv::Size> size) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path, 0, "", "missing");
  RequireRegularFile(path);  // imread would wait on a FIFO
  // The header is checked before decoding: imread allocates the whole image the header claims
  // (a 90-byte file can claim 32832 x 24624 pixels, 2.4 GB as colour).
  const PngHeader h = ReadPngHeader(path);
  const std::string claimed = std::to_string(h.width) + "x" + std::to_string(h.height);
  if (size && (h.width != size->width || h.height != size->height)) {
    throw InputError(path, 0, "",
                     "is " + claimed + " but camera.json says " + std::to_string(size->width) +
                         "x" + std::to_string(size->height));
  }
  if (h.width < 1 || h.height < 1 || h.width > kMaxImageSide || h.height > kMaxImageSide) {
    throw InputError(
        path, 0, "",
        "is " + claimed + "; each side must be in [1, " + std::to_string(kMaxImageSide) + "] px");
  }
  // read unchanged, a single 16-bit channel must be a 16-bit grey PNG
  if (flags == cv::IMREAD_UNCHANGED && type == CV_16UC1 &&
      (h.bit_depth != 16 || h.colour_type != 0)) {
    throw InputError(path, 0, "", std::string("must be ") + what);
  }
  cv::Mat img = cv::imread(path, flags);
  if (img.empty()) throw InputError(path, 0, "", "cannot be read as an image");
  if (img.type() != type) throw InputError(path, 0, "", std::string("must be ") + what);
  if (img.cols != h.width || img.rows != h.height)
    throw InputError(path, 0, "", "cannot be read as an image");
  return img;
}

void WriteImageFile(const std::string& path, const cv::Mat& img) {
  std::vector<uchar> encoded;
  bool ok = false;
  try {
    ok = cv::imencode(fs::path(path).extension().string(), img, encoded);
  } catch (const cv::Exception& e) {
    throw IoError(path, std::string("cannot encode the image: ") + e.what());
  }
  if (!ok) throw IoError(path, "cannot encode the image");
  WriteOutputFile(path, std::string(encoded.begin(), encoded.end()));
}

namespace {

cv::Mat ReadImage(const std::string& path, int flags, int type, const CameraIntrinsics& k,
                  const char* what) {
  return ReadImageFile(path, flags, type, what, cv::Size(k.width, k.height));
}

}  // namespace

Frame ReadFrame(const std::string& dir) {
  Frame f;
  f.camera = ReadCameraJson((fs::path(dir) / "camera.json").string());
  const CameraIntrinsics& k = f.camera.intrinsics;
  cv::Mat bgr = ReadImage((fs::path(dir) / "rgb.png").string(), cv::IMREAD_COLOR, CV_8UC3, k,
                          "an 8-bit colour image");
  cv::cvtColor(bgr, f.rgb, cv::COLOR_BGR2RGB);
  f.depth = ReadImage((fs::path(dir) / "depth.png").string(), cv::IMREAD_UNCHANGED, CV_16UC1, k,
                      "a 16-bit single-channel image");
  const std::string mask = (fs::path(dir) / "mask.png").string();
  std::error_code ec;
  if (fs::exists(mask, ec)) {
    f.mask = ReadImage(mask, cv::IMREAD_UNCHANGED, CV_16UC1, k, "a 16-bit single-channel image");
  }
  return f;
}

void WriteFrame(const std::string& dir, const Frame& f) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw IoError(dir, "cannot create the directory", ec.value());
  TT_DEMAND(f.rgb.type() == CV_8UC3 && f.depth.type() == CV_16UC1);
  cv::Mat bgr;
  cv::cvtColor(f.rgb, bgr, cv::COLOR_RGB2BGR);
  WriteImageFile((fs::path(dir) / "rgb.png").string(), bgr);
  WriteImageFile((fs::path(dir) / "depth.png").string(), f.depth);
  if (!f.mask.empty()) {
    TT_DEMAND(f.mask.type() == CV_16UC1);
    WriteImageFile((fs::path(dir) / "mask.png").string(), f.mask);
  }
  WriteCameraJson((fs::path(dir) / "camera.json").string(), f.camera);
}

}  // namespace traytwin::io

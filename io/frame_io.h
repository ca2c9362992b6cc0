#pragma once
/// Reading and writing the frame directory of perception/frame.h: rgb.png, depth.png, the
/// optional mask.png and camera.json.

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <optional>
#include <string>

#include "perception/camera.h"
#include "perception/frame.h"

namespace traytwin::io {

/// Reads a frame directory. Throws InputError naming the file for a missing or unreadable file,
/// a wrong image type, or images whose size disagrees with camera.json. mask.png is optional.
perception::Frame ReadFrame(const std::string& dir);

/// Writes rgb.png, depth.png, camera.json and, when the frame has one, mask.png into `dir`
/// (created if needed). Each file is written as WriteOutputFile does (common/output_file.h): a
/// reader never sees a half-written file. Throws IoError when writing fails.
void WriteFrame(const std::string& dir, const perception::Frame& frame);

/// Reads one PNG file (OpenCV's imread `flags`). Throws InputError naming the file when it is
/// missing, no PNG, unreadable, not of `type` (`what` says what it must be: "an 8-bit colour
/// image"), larger than kMaxImageSide a side or, when `size` is given, of another size. The size
/// is checked from the file's header, before the image is decoded.
cv::Mat ReadImageFile(const std::string& path, int flags, int type, const char* what,
                      std::optional<cv::Size> size = std::nullopt);
/// Writes an image (format by the path's extension) as WriteOutputFile does. Throws IoError
/// naming the file when it cannot be encoded or written.
void WriteImageFile(const std::string& path, const cv::Mat& image);

/// Reads camera.json. Throws InputError naming the file, the key and the allowed range for
/// anything missing or impossible: width and height in [1, kMaxImageSide] px, fx and fy in
/// [kMinFocalPx, kMaxFocalPx] px, cx and cy within half an image of the image, depth_scale in
/// [1e-6, 1] m, a rigid X_WC.
perception::CameraInfo ReadCameraJson(const std::string& path);
/// The same checks on camera.json's content; messages name `name` for the file.
perception::CameraInfo CameraFromJson(const nlohmann::json& j, const std::string& name);
void WriteCameraJson(const std::string& path, const perception::CameraInfo& camera);

}  // namespace traytwin::io

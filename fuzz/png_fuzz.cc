// A frame's image files: the same bytes read as rgb.png (8-bit colour) and as depth.png (16-bit
// single channel, read as mask.png is), as the frame reader reads them.

#include <cstdint>

#include <opencv2/imgcodecs.hpp>

#include "fuzz/fuzz_input.h"
#include "perception/frame.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using traytwin::perception::ReadImageFile;
  traytwin::fuzz::ReadAsFile(data, size, "rgb.png", [](const std::string& path) {
    ReadImageFile(path, cv::IMREAD_COLOR, CV_8UC3, "an 8-bit colour image");
  });
  traytwin::fuzz::ReadAsFile(data, size, "depth.png", [](const std::string& path) {
    ReadImageFile(path, cv::IMREAD_UNCHANGED, CV_16UC1, "a 16-bit single-channel image");
  });
  return 0;
}

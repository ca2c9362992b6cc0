// A frame's image files: the same bytes read as rgb.png (8-bit colour) and as depth.png (16-bit
// single channel, read as mask.png is), as the frame reader reads them. Each PNG chunk is given
// its right CRC first, so that mutations reach the decoder instead of failing libpng's check.

#include <array>
#include <cstdint>
#include <opencv2/imgcodecs.hpp>
#include <vector>

#include "fuzz/fuzz_input.h"
#include "io/frame_io.h"

namespace {

uint32_t Crc32(const uint8_t* data, size_t size) {
  static const std::array<uint32_t, 256> table = [] {
    std::array<uint32_t, 256> t{};
    for (uint32_t n = 0; n < 256; ++n) {
      uint32_t c = n;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xedb88320u ^ (c >> 1) : c >> 1;
      t[n] = c;
    }
    return t;
  }();
  uint32_t c = 0xffffffffu;
  for (size_t i = 0; i < size; ++i) c = table[(c ^ data[i]) & 0xff] ^ (c >> 8);
  return c ^ 0xffffffffu;
}

// after the 8-byte signature, chunks of length (4 bytes, big-endian), type (4), data, CRC (4)
// of type and data
void FixChunkCrcs(std::vector<uint8_t>* png) {
  std::vector<uint8_t>& b = *png;
  size_t at = 8;
  while (at + 12 <= b.size()) {
    const size_t length =
        (size_t{b[at]} << 24) | (size_t{b[at + 1]} << 16) | (size_t{b[at + 2]} << 8) | b[at + 3];
    if (length > b.size() - at - 12) break;
    const uint32_t crc = Crc32(&b[at + 4], length + 4);
    for (int k = 0; k < 4; ++k) b[at + 8 + length + k] = static_cast<uint8_t>(crc >> (24 - 8 * k));
    at += length + 12;
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using traytwin::io::ReadImageFile;
  std::vector<uint8_t> png(data, data + size);
  FixChunkCrcs(&png);
  traytwin::fuzz::ReadAsFile(png.data(), png.size(), "rgb.png", [](const std::string& path) {
    ReadImageFile(path, cv::IMREAD_COLOR, CV_8UC3, "an 8-bit colour image");
  });
  traytwin::fuzz::ReadAsFile(png.data(), png.size(), "depth.png", [](const std::string& path) {
    ReadImageFile(path, cv::IMREAD_UNCHANGED, CV_16UC1, "a 16-bit single-channel image");
  });
  return 0;
}

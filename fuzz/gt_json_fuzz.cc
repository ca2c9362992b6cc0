// gt.json, the ground truth of a frame.

#include <cstdint>

#include "fuzz/fuzz_input.h"
#include "perception/ground_truth.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  traytwin::fuzz::ReadAsFile(data, size, "gt.json", [](const std::string& path) {
    traytwin::perception::ReadGroundTruth(path);
  });
  return 0;
}

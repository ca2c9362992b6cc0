// gt.json, the ground truth of a frame.

#include <cstdint>

#include "fuzz/fuzz_input.h"
#include "io/ground_truth_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  traytwin::fuzz::ReadAsFile(data, size, "gt.json",
                             [](const std::string& path) { traytwin::io::ReadGroundTruth(path); });
  return 0;
}

// poses.json, perception's output as eval reads it back.

#include <cstdint>

#include "fuzz/fuzz_input.h"
#include "io/poses_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  traytwin::fuzz::ReadAsFile(data, size, "poses.json",
                             [](const std::string& path) { traytwin::io::ReadPoses(path); });
  return 0;
}

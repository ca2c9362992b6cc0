// camera.json as the frame reader reads it.

#include <cstdint>

#include "fuzz/fuzz_input.h"
#include "io/frame_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  traytwin::fuzz::ReadAsFile(data, size, "camera.json", traytwin::io::ReadCameraJson);
  return 0;
}

// tray.json, the tray prior of a frame.

#include <cstdint>

#include "fuzz/fuzz_input.h"
#include "io/tray_prior_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  traytwin::fuzz::ReadAsFile(data, size, "tray.json", traytwin::io::ReadTrayPrior);
  return 0;
}

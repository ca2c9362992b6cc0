// The scene loader on any text: a checked scene, or an InputError naming what is wrong.

#include <cstdint>
#include <string>

#include "common/errors.h"
#include "sim/scene.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    traytwin::sim::LoadSceneText(text, "fuzz.yaml", TRAYTWIN_SOURCE_DIR "/scenes");
  } catch (const traytwin::InputError&) {
  }
  return 0;
}

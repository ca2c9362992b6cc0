#include "fuzz/fuzz_input.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>

namespace traytwin::fuzz {

namespace fs = std::filesystem;

namespace {

struct Scratch {
  std::string dir = (fs::temp_directory_path() / "traytwin_fuzz_XXXXXX").string();
  Scratch() { TT_DEMAND(::mkdtemp(dir.data()) != nullptr); }
  ~Scratch() {
    std::error_code ignored;
    fs::remove_all(dir, ignored);
  }
};

}  // namespace

const std::string& ScratchDir() {
  static const Scratch scratch;
  return scratch.dir;
}

std::string WriteInput(const uint8_t* data, size_t size, const std::string& name) {
  const std::string path = ScratchDir() + "/" + name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  out.close();
  TT_DEMAND(out.good());
  return path;
}

}  // namespace traytwin::fuzz

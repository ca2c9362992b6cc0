#pragma once
/// What the fuzz targets share. The readers take paths, so an input is written to a file first.
/// A bad input may be refused with an InputError (what every reader promises); anything else
/// that escapes a target (another exception, a failed TT_DEMAND, a crash, a sanitizer report)
/// is a finding.

#include <cstddef>
#include <cstdint>
#include <string>

#include "common/errors.h"

namespace traytwin::fuzz {

/// This process's scratch directory under $TMPDIR (created on first use, removed at exit).
const std::string& ScratchDir();

/// Writes `data` to the file `name` in ScratchDir() and returns its path.
std::string WriteInput(const uint8_t* data, size_t size, const std::string& name);

/// Writes the input to `name` and runs `read(path)`; an InputError is a valid outcome.
template <typename Read>
void ReadAsFile(const uint8_t* data, size_t size, const std::string& name, Read read) {
  const std::string path = WriteInput(data, size, name);
  try {
    read(path);
  } catch (const InputError&) {
  }
}

}  // namespace traytwin::fuzz

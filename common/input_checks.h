#pragma once
/// Checks shared by every reader of user input: files must be regular files, and messages
/// quote only a short excerpt of a bad value.

#include <cstddef>
#include <string>

namespace traytwin {

/// Throws InputError naming `path` when it does not exist or is not a regular file (a
/// directory, FIFO, socket or device: "not a regular file (a FIFO)"). Uses stat only, so it
/// never opens (or blocks on) what `path` names.
void RequireRegularFile(const std::string& path);

/// The whole content of the regular file `path`. Throws InputError naming the file when it is
/// missing, not a regular file, or cannot be read. A FIFO is refused without blocking.
std::string ReadRegularFile(const std::string& path);

/// `text` for an error message: at most `max_chars` bytes (cut at a character boundary, then
/// "..."), line breaks and other control characters shown as escapes.
std::string Excerpt(const std::string& text, size_t max_chars = 40);

}  // namespace traytwin

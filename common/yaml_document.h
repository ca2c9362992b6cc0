#pragma once
/// The one way traytwin reads YAML: a single document, no key twice.
///
/// yaml-cpp keeps every pair of a map, a repeated key included, and lookups find the first, so
/// `seed: 1` then `seed: 7` would silently give 1; a second document after `---` or `...`
/// would be ignored. Both are refused here, for every YAML file the project reads.

#include <string>

namespace YAML {
class Node;
}

namespace traytwin::yaml {

/// Parses YAML `text`; `name` stands for the file in messages. Returns the document's root (a
/// null node for text holding no document). Throws InputError naming `name` and the line for
/// a syntax error, a key given twice in one map at any depth (naming the dotted key, e.g.
/// `tray.rows` or `cells[2].seed`, and the line of its first occurrence), a key that is not
/// plain text, and a second document.
YAML::Node ParseDocument(const std::string& text, const std::string& name);

/// Reads and parses `file` as ParseDocument does. Throws InputError when the file is missing,
/// not a regular file (a directory, FIFO, socket or device; never blocks on a FIFO) or
/// unreadable.
YAML::Node ReadDocument(const std::string& file);

}  // namespace traytwin::yaml

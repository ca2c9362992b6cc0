#include "common/yaml_document.h"

#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include <map>
#include <sstream>
#include <vector>

#include "common/errors.h"
#include "common/input_checks.h"

namespace traytwin::yaml {
namespace {

// Walks the parser's events of one document, refusing a key given twice in a map and a key
// that is not plain text. Aliases arrive as one event, so a document of nested aliases costs
// no more than its text.
class StrictEvents : public YAML::EventHandler {
 public:
  explicit StrictEvents(std::string name) : name_(std::move(name)) {}

  void OnDocumentStart(const YAML::Mark&) override {}
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& mark, YAML::anchor_t) override { Node(mark, nullptr); }
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t) override { Node(mark, nullptr); }
  void OnScalar(const YAML::Mark& mark, const std::string&, YAML::anchor_t,
                const std::string& value) override {
    Node(mark, &value);
  }
  void OnSequenceStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t,
                       YAML::EmitterStyle::value) override {
    Node(mark, nullptr);
    levels_.emplace_back(false);
  }
  void OnSequenceEnd() override { levels_.pop_back(); }
  void OnMapStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t,
                  YAML::EmitterStyle::value) override {
    Node(mark, nullptr);
    levels_.emplace_back(true);
  }
  void OnMapEnd() override { levels_.pop_back(); }

 private:
  struct Level {
    explicit Level(bool is_map) : map(is_map) {}
    bool map;
    bool expect_key = true;  // maps: the next node is a key
    int index = -1;          // sequences: the current item
    bool has_key = false;
    std::string key;  // maps: the current key, or the one whose value is being read
    std::map<std::string, int> key_lines;
  };

  // The dotted path of the node being read ("tray.rows", "cells[2].seed").
  std::string Path() const {
    std::string path;
    for (const Level& l : levels_) {
      if (!l.map) {
        path += "[" + std::to_string(l.index) + "]";
      } else if (l.has_key) {
        path += (path.empty() ? "" : ".") + Excerpt(l.key);
      }
    }
    return path;
  }

  // Every node, before a collection's own level is pushed; `scalar` is its text if it is one.
  void Node(const YAML::Mark& mark, const std::string* scalar) {
    if (levels_.empty()) return;
    Level& top = levels_.back();
    if (!top.map) {
      ++top.index;
      return;
    }
    if (!top.expect_key) {
      top.expect_key = true;  // a value
      return;
    }
    const int line = mark.line + 1;
    if (!scalar)
      throw InputError(name_, line, Path(),
                       "a key must be plain text, not a list, map, alias or null");
    top.key = *scalar;
    top.has_key = true;
    top.expect_key = false;
    const auto [it, first] = top.key_lines.emplace(*scalar, line);
    if (!first) {
      throw InputError(name_, line, Path(),
                       "duplicate key; first given on line " + std::to_string(it->second) +
                           " (a key may appear once in a map)");
    }
  }

  std::string name_;
  std::vector<Level> levels_;
};

// Counts documents, remembering where the second starts.
class DocumentCounter : public YAML::EventHandler {
 public:
  void OnDocumentStart(const YAML::Mark& mark) override { line = mark.line + 1; }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
  void OnAlias(const YAML::Mark&, YAML::anchor_t) override {}
  void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t,
                const std::string&) override {}
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                       YAML::EmitterStyle::value) override {}
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                  YAML::EmitterStyle::value) override {}
  void OnMapEnd() override {}
  int line = 0;
};

}  // namespace

YAML::Node ParseDocument(const std::string& text, const std::string& name) {
  try {
    std::istringstream in(text);
    YAML::Parser parser(in);
    StrictEvents strict(name);
    if (!parser.HandleNextDocument(strict)) return YAML::Node();
    DocumentCounter second;
    if (parser.HandleNextDocument(second)) {
      throw InputError(
          name, second.line, "",
          "a second YAML document starts here (after '---' or '...'); a file holds one");
    }
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(name, e.mark.line + 1, "", "YAML syntax error: " + e.msg);
  }
}

YAML::Node ReadDocument(const std::string& file) {
  return ParseDocument(ReadRegularFile(file), file);
}

}  // namespace traytwin::yaml

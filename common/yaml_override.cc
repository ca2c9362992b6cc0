#include "common/yaml_fields.h"

// The keys a field list has, and a document with one of its keys set to a value (what a
// scene's overrides and a sweep's cells are made with).

#include <yaml-cpp/yaml.h>

#include "common/errors.h"
#include "common/input_checks.h"
#include "common/yaml_document.h"

namespace traytwin::yaml {

namespace {

// Collects the dotted keys of a field list.
class KeyCollector : public FieldVisitor {
 public:
  KeyCollector(std::string prefix, std::vector<std::string>* keys)
      : prefix_(std::move(prefix)), keys_(keys) {}
  void Number(const char* key, double*, Unit, Range, const char*) override { Add(key); }
  void Integer(const char* key, int*, Range, const char*) override { Add(key); }
  void AutoNumber(const char* key, std::optional<double>*, Unit, Range, const char*) override {
    Add(key);
  }
  void AutoInteger(const char* key, std::optional<int>*, Range, const char*) override { Add(key); }
  void Flag(const char* key, bool*, const char*) override { Add(key); }
  void Text(const char* key, std::string*, const char*) override { Add(key); }
  void Choice(const char* key, int*, const std::vector<const char*>&, const char*) override {
    Add(key);
  }
  void Vector3(const char* key, Eigen::Vector3d*, Unit, Range, const char*) override { Add(key); }
  void CellList(const char* key, std::vector<Cell>*, const char*) override { Add(key); }
  void Section(const char* key, const std::function<void(FieldVisitor&)>& fields,
               const char*) override {
    KeyCollector inner(prefix_ + key + ".", keys_);
    fields(inner);
  }

 private:
  void Add(const char* key) { keys_->push_back(prefix_ + key); }
  std::string prefix_;
  std::vector<std::string>* keys_;
};

}  // namespace

std::vector<std::string> Keys(const FieldList& fields) {
  std::vector<std::string> keys;
  KeyCollector collector("", &keys);
  fields(collector);
  return keys;
}

std::string Override(const std::string& text, const std::string& name, const std::string& key,
                     const std::string& value) {
  YAML::Node root = ParseDocument(text, name);
  YAML::Node parsed;
  try {
    parsed = ParseDocument(value, name);
  } catch (const InputError& e) {
    throw InputError(name, 0, key, "'" + Excerpt(value) + "' is not a YAML value: " + e.message());
  }
  if (!root || root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  std::vector<std::string> path;
  for (size_t start = 0;;) {
    const size_t dot = key.find('.', start);
    path.push_back(key.substr(start, dot == std::string::npos ? std::string::npos : dot - start));
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  // yaml-cpp nodes are handles: walking with operator[] on a copy edits the tree
  std::vector<YAML::Node> chain{root};
  for (size_t i = 0; i + 1 < path.size(); ++i) {
    YAML::Node next = chain.back()[path[i]];
    if (next && !next.IsNull() && !next.IsMap()) {
      throw InputError(name, 0, key, "'" + Excerpt(path[i]) + "' is not a section");
    }
    if (!next || next.IsNull()) {
      chain.back()[path[i]] = YAML::Node(YAML::NodeType::Map);
      next = chain.back()[path[i]];
    }
    chain.push_back(next);
  }
  chain.back()[path.back()] = parsed;
  YAML::Emitter out;
  out << root;
  return std::string(out.c_str()) + "\n";
}

}  // namespace traytwin::yaml

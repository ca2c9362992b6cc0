#include "common/yaml_fields.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <set>

#include "common/errors.h"
#include "common/input_checks.h"
#include "common/yaml_document.h"

namespace traytwin::yaml {
namespace {

std::string Join(const std::string& prefix, const char* key) {
  return prefix.empty() ? std::string(key) : prefix + "." + key;
}

std::string Quote(const YAML::Node& node) {
  if (node.IsScalar()) return "'" + Excerpt(node.Scalar()) + "'";
  if (node.IsSequence()) return "a list";
  if (node.IsMap()) return "a map";
  return "nothing";
}

// Reads one map through a field list, remembering which keys were used.
class Loader : public FieldVisitor {
 public:
  Loader(const YAML::Node& node, std::string prefix, SourceMap* source)
      : node_(node), prefix_(std::move(prefix)), source_(source) {
    for (const auto& item : node_) {
      const std::string key = item.first.Scalar();
      source_->Record(Join(prefix_, key.c_str()), item.first.Mark().line + 1);
    }
  }

  void CheckUnknownKeys() const {
    for (const auto& item : node_) {
      const std::string key = item.first.Scalar();
      if (used_.count(key)) continue;
      std::string known;
      for (const std::string& k : declared_) known += (known.empty() ? "" : ", ") + k;
      Fail(item.first, Join(prefix_, Excerpt(key).c_str()),
           "unknown key (known keys here: " + known + ")");
    }
  }

  void Number(const char* key, double* value, Unit unit, Range range, const char* doc) override {
    const YAML::Node n = Find(key);
    if (!n) return;
    const double v = ReadDouble(n, key);
    CheckRange(n, key, v, range, unit);
    *value = v / PerSi(unit);
  }

  void Integer(const char* key, int* value, Range range, const char* doc) override {
    const YAML::Node n = Find(key);
    if (!n) return;
    *value = ReadInteger(n, key, range);
  }

  void AutoNumber(const char* key, std::optional<double>* value, Unit unit, Range range,
                  const char* doc) override {
    const YAML::Node n = Find(key);
    if (!n) return;
    if (IsAuto(n)) {
      value->reset();
      return;
    }
    double v = 0;
    if (!n.IsScalar() || !YAML::convert<double>::decode(n, v)) {
      Fail(n, Join(prefix_, key), "expected a number or auto, got " + Quote(n));
    }
    if (!std::isfinite(v))
      Fail(n, Join(prefix_, key), "expected a finite number or auto, got " + Quote(n));
    CheckRange(n, key, v, range, unit);
    *value = v / PerSi(unit);
  }

  void AutoInteger(const char* key, std::optional<int>* value, Range range,
                   const char* doc) override {
    const YAML::Node n = Find(key);
    if (!n) return;
    if (IsAuto(n)) {
      value->reset();
      return;
    }
    *value = ReadInteger(n, key, range, " or auto");
  }

  void Flag(const char* key, bool* value, const char* doc) override {
    const YAML::Node n = Find(key);
    if (!n) return;
    bool v = false;
    if (!n.IsScalar() || !YAML::convert<bool>::decode(n, v)) {
      Fail(n, Join(prefix_, key), "expected true or false, got " + Quote(n));
    }
    *value = v;
  }

  void Text(const char* key, std::string* value, const char* doc) override {
    const YAML::Node n = Find(key);
    if (!n) return;
    if (n.IsNull()) {
      *value = "";
      return;
    }
    if (!n.IsScalar()) Fail(n, Join(prefix_, key), "expected text, got " + Quote(n));
    *value = n.Scalar();
  }

  void Choice(const char* key, int* value, const std::vector<const char*>& names,
              const char* doc) override {
    const YAML::Node n = Find(key);
    if (!n) return;
    std::string allowed;
    for (const char* name : names) allowed += (allowed.empty() ? "" : ", ") + std::string(name);
    if (n.IsScalar()) {
      for (size_t i = 0; i < names.size(); ++i) {
        if (n.Scalar() == names[i]) {
          *value = static_cast<int>(i);
          return;
        }
      }
    }
    Fail(n, Join(prefix_, key), Quote(n) + " is not one of: " + allowed);
  }

  void Vector3(const char* key, Eigen::Vector3d* value, Unit unit, Range range,
               const char* doc) override {
    const YAML::Node n = Find(key);
    if (!n) return;
    if (!n.IsSequence() || n.size() != 3) {
      Fail(n, Join(prefix_, key), "expected a list of 3 numbers, got " + Quote(n));
    }
    Eigen::Vector3d v;
    for (int i = 0; i < 3; ++i) {
      v[i] = ReadDouble(n[i], key);
      CheckRange(n[i], key, v[i], range, unit);
    }
    *value = v / PerSi(unit);
  }

  void CellList(const char* key, std::vector<Cell>* value, const char* doc) override {
    const YAML::Node n = Find(key);
    if (!n) return;
    if (n.IsNull()) {
      value->clear();
      return;
    }
    if (!n.IsSequence()) Fail(n, Join(prefix_, key), "expected a list of [row, col] pairs");
    std::vector<Cell> cells;
    for (const YAML::Node& item : n) {
      // each item's line, for messages about holes that conflict
      source_->Record(Join(prefix_, key) + "[" + std::to_string(cells.size()) + "]",
                      item.Mark().line + 1);
      Cell cell{};
      if (!item.IsSequence() || item.size() != 2 || !YAML::convert<int>::decode(item[0], cell[0]) ||
          !YAML::convert<int>::decode(item[1], cell[1])) {
        Fail(item, Join(prefix_, key),
             "expected [row, col] with whole numbers, got " + Quote(item));
      }
      cells.push_back(cell);
    }
    *value = std::move(cells);
  }

  void Section(const char* key, const FieldList& fields, const char* doc) override {
    const YAML::Node n = Find(key);
    if (!n) return;
    if (n.IsNull()) return;  // "key:" with nothing below keeps the defaults
    if (!n.IsMap()) Fail(n, Join(prefix_, key), "expected a map of keys, got " + Quote(n));
    Loader child(n, Join(prefix_, key), source_);
    fields(child);
    child.CheckUnknownKeys();
  }

 private:
  YAML::Node Find(const char* key) {
    declared_.push_back(key);
    used_.insert(key);
    return node_[key];
  }

  [[noreturn]] void Fail(const YAML::Node& n, const std::string& key,
                         const std::string& message) const {
    throw InputError(source_->file(), n.Mark().line + 1, key, message);
  }

  static bool IsAuto(const YAML::Node& n) { return n.IsScalar() && n.Scalar() == "auto"; }

  int ReadInteger(const YAML::Node& n, const char* key, Range range,
                  const char* alternative = "") const {
    int v = 0;
    if (!n.IsScalar() || !YAML::convert<int>::decode(n, v)) {
      Fail(n, Join(prefix_, key),
           std::string("expected a whole number") + alternative + ", got " + Quote(n));
    }
    CheckRange(n, key, v, range, Unit::kNone);
    return v;
  }

  double ReadDouble(const YAML::Node& n, const char* key) const {
    double v = 0;
    if (!n.IsScalar() || !YAML::convert<double>::decode(n, v)) {
      Fail(n, Join(prefix_, key), "expected a number, got " + Quote(n));
    }
    if (!std::isfinite(v)) Fail(n, Join(prefix_, key), "expected a finite number, got " + Quote(n));
    return v;
  }

  void CheckRange(const YAML::Node& n, const char* key, double v, Range range, Unit unit) const {
    if (v < range.lo || v > range.hi) {
      Fail(n, Join(prefix_, key),
           FormatNumber(v) + " is out of range; allowed " + RangeText(range, unit));
    }
  }

  YAML::Node node_;
  std::string prefix_;
  SourceMap* source_;
  std::vector<std::string> declared_;
  std::set<std::string> used_;
};

SourceMap LoadNode(const YAML::Node& root, const std::string& name, const FieldList& fields) {
  SourceMap source(name);
  if (!root || root.IsNull()) return source;  // an empty file: every default
  if (!root.IsMap()) throw InputError(name, root.Mark().line + 1, "", "expected a map of keys");
  Loader loader(root, "", &source);
  fields(loader);
  loader.CheckUnknownKeys();
  return source;
}

// An SI value in its file unit. A value converted from degrees or millimetres carries the
// conversion's rounding (420 deg/s comes back as 420.00000000000006): 12 significant digits
// drop it and keep far more precision than a scene needs.
std::string FormatInUnit(double si, Unit unit) {
  const double v = si * PerSi(unit);
  if (PerSi(unit) == 1.0 || !std::isfinite(v)) return FormatNumber(v);
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.12g", v);
  return FormatNumber(std::strtod(buf, nullptr));
}

// Writes every field with its documentation as a comment.
class Saver : public FieldVisitor {
 public:
  explicit Saver(YAML::Emitter* out) : out_(out) {}

  void Number(const char* key, double* value, Unit unit, Range range, const char* doc) override {
    *out_ << YAML::Key << key << YAML::Value << Raw(FormatInUnit(*value, unit))
          << YAML::Comment(Comment(doc, unit, range));
  }
  void Integer(const char* key, int* value, Range range, const char* doc) override {
    *out_ << YAML::Key << key << YAML::Value << *value
          << YAML::Comment(Comment(doc, Unit::kNone, range));
  }
  void AutoNumber(const char* key, std::optional<double>* value, Unit unit, Range range,
                  const char* doc) override {
    *out_ << YAML::Key << key << YAML::Value << (*value ? Raw(FormatInUnit(**value, unit)) : "auto")
          << YAML::Comment(Comment(doc, unit, range));
  }
  void AutoInteger(const char* key, std::optional<int>* value, Range range,
                   const char* doc) override {
    *out_ << YAML::Key << key << YAML::Value << (*value ? std::to_string(**value) : "auto")
          << YAML::Comment(Comment(doc, Unit::kNone, range));
  }
  void Flag(const char* key, bool* value, const char* doc) override {
    *out_ << YAML::Key << key << YAML::Value << *value << YAML::Comment(doc);
  }
  void Text(const char* key, std::string* value, const char* doc) override {
    *out_ << YAML::Key << key << YAML::Value << YAML::DoubleQuoted << *value << YAML::Comment(doc);
  }
  void Choice(const char* key, int* value, const std::vector<const char*>& names,
              const char* doc) override {
    std::string allowed;
    for (const char* n : names) allowed += (allowed.empty() ? "" : " | ") + std::string(n);
    *out_ << YAML::Key << key << YAML::Value << names.at(*value)
          << YAML::Comment(std::string(doc) + " (" + allowed + ")");
  }
  void Vector3(const char* key, Eigen::Vector3d* value, Unit unit, Range range,
               const char* doc) override {
    *out_ << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (int i = 0; i < 3; ++i) *out_ << Raw(FormatInUnit((*value)[i], unit));
    *out_ << YAML::EndSeq << YAML::Comment(Comment(doc, unit, range));
  }
  void CellList(const char* key, std::vector<Cell>* value, const char* doc) override {
    *out_ << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (const Cell& c : *value)
      *out_ << YAML::Flow << YAML::BeginSeq << c[0] << c[1] << YAML::EndSeq;
    *out_ << YAML::EndSeq << YAML::Comment(doc);
  }
  void Section(const char* key, const FieldList& fields, const char* doc) override {
    *out_ << YAML::Key << key << YAML::Comment(doc) << YAML::Value << YAML::BeginMap;
    fields(*this);
    *out_ << YAML::EndMap;
  }

 private:
  // Numbers go out as plain scalars so that "24" stays "24".
  static std::string Raw(const std::string& s) { return s; }

  static std::string Comment(const char* doc, Unit unit, Range range) {
    std::string c = doc;
    if (std::isfinite(range.lo) || std::isfinite(range.hi))
      c += " " + RangeText(range, unit);
    else if (unit != Unit::kNone)
      c += std::string(" (") + UnitName(unit) + ")";
    return c;
  }

  YAML::Emitter* out_;
};

// Markdown rows: key, default, unit, range, meaning.
class Describer : public FieldVisitor {
 public:
  explicit Describer(std::string prefix, std::string* out)
      : prefix_(std::move(prefix)), out_(out) {}

  void Number(const char* key, double* value, Unit unit, Range range, const char* doc) override {
    Row(key, FormatInUnit(*value, unit), unit, RangeOrDash(range), doc);
  }
  void Integer(const char* key, int* value, Range range, const char* doc) override {
    Row(key, std::to_string(*value), Unit::kNone, RangeOrDash(range), doc);
  }
  void AutoNumber(const char* key, std::optional<double>* value, Unit unit, Range range,
                  const char* doc) override {
    Row(key, *value ? FormatInUnit(**value, unit) : "auto", unit, RangeOrDash(range) + ", auto",
        doc);
  }
  void AutoInteger(const char* key, std::optional<int>* value, Range range,
                   const char* doc) override {
    Row(key, *value ? std::to_string(**value) : "auto", Unit::kNone, RangeOrDash(range) + ", auto",
        doc);
  }
  void Flag(const char* key, bool* value, const char* doc) override {
    Row(key, *value ? "true" : "false", Unit::kNone, "true, false", doc);
  }
  void Text(const char* key, std::string* value, const char* doc) override {
    Row(key, value->empty() ? "\"\"" : "`" + *value + "`", Unit::kNone, "text", doc);
  }
  void Choice(const char* key, int* value, const std::vector<const char*>& names,
              const char* doc) override {
    std::string allowed;
    for (const char* n : names)
      allowed += (allowed.empty() ? "" : ", ") + std::string("`") + n + "`";
    Row(key, std::string("`") + names.at(*value) + "`", Unit::kNone, allowed, doc);
  }
  void Vector3(const char* key, Eigen::Vector3d* value, Unit unit, Range range,
               const char* doc) override {
    std::string v = "[";
    for (int i = 0; i < 3; ++i) v += (i ? ", " : "") + FormatInUnit((*value)[i], unit);
    Row(key, v + "]", unit, RangeOrDash(range), doc);
  }
  void CellList(const char* key, std::vector<Cell>* value, const char* doc) override {
    std::string v = "[";
    for (size_t i = 0; i < value->size(); ++i) {
      v += (i ? ", " : "") + std::string("[") + std::to_string((*value)[i][0]) + ", " +
           std::to_string((*value)[i][1]) + "]";
    }
    Row(key, v + "]", Unit::kNone, "[row, col] pairs", doc);
  }
  void Section(const char* key, const FieldList& fields, const char* doc) override {
    Describer child(Join(prefix_, key), out_);
    fields(child);
  }

 private:
  static std::string RangeOrDash(Range r) {
    if (!std::isfinite(r.lo) && !std::isfinite(r.hi)) return "any";
    return FormatNumber(r.lo) + " to " + FormatNumber(r.hi);
  }
  void Row(const char* key, const std::string& def, Unit unit, const std::string& range,
           const char* doc) {
    *out_ += "| `" + Join(prefix_, key) + "` | " + def + " | " +
             (unit == Unit::kNone ? "" : UnitName(unit)) + " | " + range + " | " + doc + " |\n";
  }
  std::string prefix_;
  std::string* out_;
};

}  // namespace

int SourceMap::LineOf(const std::string& key) const {
  const auto it = lines_.find(key);
  return it == lines_.end() ? 0 : it->second;
}

SourceMap LoadFile(const std::string& file, const FieldList& fields) {
  return LoadNode(ReadDocument(file), file, fields);
}

SourceMap LoadText(const std::string& text, const std::string& name, const FieldList& fields) {
  return LoadNode(ParseDocument(text, name), name, fields);
}

std::string Save(const FieldList& fields) {
  YAML::Emitter out;
  out << YAML::BeginMap;
  Saver saver(&out);
  fields(saver);
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

std::string Describe(const FieldList& fields) {
  std::string out;
  Describer d("", &out);
  fields(d);
  return out;
}

}  // namespace traytwin::yaml

#include "common/json_reader.h"

#include <cmath>
#include <cstdint>
#include <limits>
#include <set>
#include <vector>

#include "common/errors.h"
#include "common/input_checks.h"
#include "common/json_io.h"
#include "common/yaml_fields.h"

namespace traytwin {
namespace {

using json = nlohmann::json;

// Follows the parser's events to refuse a key given twice in one object, naming its path.
class DuplicateKeys {
 public:
  explicit DuplicateKeys(std::string file) : file_(std::move(file)) {}

  bool operator()(int, json::parse_event_t event, json& parsed) {
    using E = json::parse_event_t;
    switch (event) {
      case E::object_start:
      case E::array_start:
        Item();
        levels_.emplace_back(event == E::object_start);
        break;
      case E::object_end:
      case E::array_end:
        levels_.pop_back();
        break;
      case E::key: {
        Level& top = levels_.back();
        top.key = parsed.get<std::string>();
        if (!top.keys.insert(top.key).second) {
          throw InputError(file_, 0, Path(), "duplicate key (a key may appear once in an object)");
        }
        break;
      }
      case E::value:
        Item();
        break;
    }
    return true;
  }

 private:
  struct Level {
    explicit Level(bool is_object) : object(is_object) {}
    bool object;
    int index = -1;
    std::string key;
    std::set<std::string> keys;
  };

  void Item() {
    if (!levels_.empty() && !levels_.back().object) ++levels_.back().index;
  }

  std::string Path() const {
    std::string path;
    for (const Level& l : levels_) {
      if (l.object)
        path += (path.empty() ? "" : ".") + Excerpt(l.key);
      else
        path += "[" + std::to_string(l.index) + "]";
    }
    return path;
  }

  std::string file_;
  std::vector<Level> levels_;
};

// A JSON value for a message, shortened.
std::string Shown(const json& v) { return Excerpt(v.dump()); }

// Whether a whole number lies in [lo, hi], compared before any narrowing (the parser keeps
// non-negative numbers unsigned).
bool IntegerIn(const json& v, int64_t lo, int64_t hi) {
  if (v.is_number_unsigned()) {
    const uint64_t u = v.get<uint64_t>();
    return hi >= 0 && u <= static_cast<uint64_t>(hi) && (lo <= 0 || u >= static_cast<uint64_t>(lo));
  }
  const int64_t i = v.get<int64_t>();
  return i >= lo && i <= hi;
}

}  // namespace

json ReadJsonDocument(const std::string& path) {
  const std::string text = ReadRegularFile(path);
  try {
    return json::parse(text, DuplicateKeys(path));
  } catch (const json::parse_error& e) {
    // the parser's message ends with the text it read last, which may be long
    std::string what = e.what();
    const size_t last = what.find("; last read: ");
    if (last != std::string::npos)
      what = what.substr(0, last) + "; last read: " + Excerpt(what.substr(last + 13));
    throw InputError(path, 0, "", "not valid JSON: " + what);
  } catch (const json::exception& e) {
    throw InputError(path, 0, "", "not valid JSON: " + Excerpt(e.what(), 120));
  }
}

bool Bounds::Contains(double v) const {
  return (open_lo ? v > lo : v >= lo) && (open_hi ? v < hi : v <= hi);
}

std::string Bounds::Text() const {
  std::string t = std::string(open_lo ? "(" : "[") + yaml::FormatNumber(lo) + ", " +
                  yaml::FormatNumber(hi) + (open_hi ? ")" : "]");
  return unit[0] ? t + " " + unit : t;
}

JsonReader::JsonReader(const json& object, std::string file, std::string prefix)
    : object_(&object), file_(std::move(file)), prefix_(std::move(prefix)) {
  if (!object.is_object()) {
    throw InputError(file_, 0, prefix_, "expected an object {...}, got " + Shown(object));
  }
}

bool JsonReader::Has(const char* key) const {
  return object_->contains(key) && !object_->at(key).is_null();
}

std::string JsonReader::Key(const std::string& key) const {
  if (key.empty()) return prefix_;
  return prefix_.empty() ? key : prefix_ + "." + key;
}

void JsonReader::Fail(const std::string& key, const std::string& message) const {
  throw InputError(file_, 0, Key(key), message);
}

const json& JsonReader::At(const char* key) const {
  if (!object_->contains(key)) Fail(key, "missing");
  return object_->at(key);
}

int JsonReader::Int(const char* key, int lo, int hi) const {
  const json& v = At(key);
  const std::string allowed = "allowed [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  if (!v.is_number_integer())
    Fail(key, "expected a whole number, got " + Shown(v) + "; " + allowed);
  if (!IntegerIn(v, lo, hi)) Fail(key, Shown(v) + " is out of range; " + allowed);
  return static_cast<int>(v.get<int64_t>());
}

double JsonReader::Number(const char* key, const Bounds& bounds) const {
  const json& v = At(key);
  if (!v.is_number())
    Fail(key, "expected a number, got " + Shown(v) + "; allowed " + bounds.Text());
  const double x = v.get<double>();
  if (!std::isfinite(x) || !bounds.Contains(x)) {
    Fail(key, Shown(v) + " is out of range; allowed " + bounds.Text());
  }
  return x;
}

bool JsonReader::Flag(const char* key) const {
  const json& v = At(key);
  if (!v.is_boolean()) Fail(key, "expected true or false, got " + Shown(v));
  return v.get<bool>();
}

std::string JsonReader::Text(const char* key) const {
  const json& v = At(key);
  if (!v.is_string()) Fail(key, "expected text, got " + Shown(v));
  return v.get<std::string>();
}

Eigen::Isometry3d JsonReader::Pose(const char* key) const {
  try {
    return GetPose(*object_, key, file_);
  } catch (const InputError& e) {
    Fail(key, e.message());
  }
}

Eigen::Vector3d JsonReader::Vector(const char* key) const {
  try {
    return GetVector(*object_, key, file_);
  } catch (const InputError& e) {
    Fail(key, e.message());
  }
}

std::array<int, 2> JsonReader::Cell(const char* key) const {
  const json& v = At(key);
  constexpr int64_t kLargest = std::numeric_limits<int>::max();
  bool ok = v.is_array() && v.size() == 2;
  for (int i = 0; ok && i < 2; ++i)
    ok = v[i].is_number_integer() && IntegerIn(v[i], -kLargest, kLargest);
  if (!ok) Fail(key, "expected [row, col], two whole numbers, got " + Shown(v));
  return {v[0].get<int>(), v[1].get<int>()};
}

std::vector<JsonReader> JsonReader::Items(const char* key) const {
  const json& v = At(key);
  if (!v.is_array()) Fail(key, "expected a list [...], got " + Shown(v));
  std::vector<JsonReader> items;
  for (size_t i = 0; i < v.size(); ++i)
    items.emplace_back(v[i], file_, Key(key) + "[" + std::to_string(i) + "]");
  return items;
}

JsonReader JsonReader::Child(const char* key) const { return JsonReader(At(key), file_, Key(key)); }

std::string HoleName(const std::array<int, 2>& hole) {
  return "hole [" + std::to_string(hole[0]) + ", " + std::to_string(hole[1]) + "]";
}

std::array<int, 2> HoleList::Read(const JsonReader& item, const char* key) {
  const std::array<int, 2> hole = item.Cell(key);
  if (hole[0] < 0 || hole[0] >= rows_ || hole[1] < 0 || hole[1] >= cols_) {
    item.Fail(key, HoleName(hole) + " is outside the " + std::to_string(rows_) + " x " +
                       std::to_string(cols_) + " tray; rows 0-" + std::to_string(rows_ - 1) +
                       ", cols 0-" + std::to_string(cols_ - 1));
  }
  Add(item, key, hole);
  return hole;
}

void HoleList::Add(const JsonReader& item, const char* key, const std::array<int, 2>& hole) {
  const auto [it, first] = first_.emplace(hole, item.Key(key));
  if (!first) item.Fail(key, HoleName(hole) + " is listed twice (first at " + it->second + ")");
}

}  // namespace traytwin

#pragma once
/// One field list per configuration struct drives loading, saving and documenting it.
///
/// A config struct exposes `void Fields(yaml::FieldVisitor& v)` that names each field once:
/// its YAML key (which carries the file unit, `pitch_mm`), a pointer to the member (always SI
/// inside: metres, radians, kilograms, seconds), the file unit, the allowed range in file
/// units, and a one-line meaning. `Load` reads a YAML document through that list, so an
/// unknown key, a wrong type or an out-of-range value is an `InputError` naming the file, the
/// line and the dotted key; `Save` writes the same list back with its documentation as
/// comments; `Describe` renders it as a Markdown table. Keys that are absent keep the default
/// the struct was constructed with.

#include <Eigen/Core>
#include <array>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace traytwin::yaml {

/// The unit a value is written in, in files. Values in memory are SI.
enum class Unit {
  kNone,
  kMm,
  kMm2,
  kDeg,
  kGram,
  kMs,
  kSecond,
  kPixel,
  kMmPerS,
  kDegPerS,
  kMmPerS2,
  kDegPerS2
};

/// How many file units make one SI unit (1000 for millimetres).
double PerSi(Unit unit);
/// Short name for documentation ("mm", "deg").
const char* UnitName(Unit unit);

/// Inclusive range of allowed values, in file units.
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
};
inline constexpr Range kAnyValue{};
/// "[lo, hi] unit", as messages and the schema table give a range.
std::string RangeText(Range r, Unit unit);

using Cell = std::array<int, 2>;  // [row, col]

class FieldVisitor {
 public:
  virtual ~FieldVisitor() = default;
  virtual void Number(const char* key, double* value, Unit unit, Range range, const char* doc) = 0;
  virtual void Integer(const char* key, int* value, Range range, const char* doc) = 0;
  /// A number that may also be written `auto`: empty means the value is derived at run time
  /// (the doc says from what); a number given overrides the derivation.
  virtual void AutoNumber(const char* key, std::optional<double>* value, Unit unit, Range range,
                          const char* doc) = 0;
  virtual void AutoInteger(const char* key, std::optional<int>* value, Range range,
                           const char* doc) = 0;
  virtual void Flag(const char* key, bool* value, const char* doc) = 0;
  virtual void Text(const char* key, std::string* value, const char* doc) = 0;
  /// A value from a fixed list of names; `*value` is the index into `names`.
  virtual void Choice(const char* key, int* value, const std::vector<const char*>& names,
                      const char* doc) = 0;
  virtual void Vector3(const char* key, Eigen::Vector3d* value, Unit unit, Range range,
                       const char* doc) = 0;
  /// A list of [row, col] pairs.
  virtual void CellList(const char* key, std::vector<Cell>* value, const char* doc) = 0;
  /// A nested map whose fields `fields` visits.
  virtual void Section(const char* key, const std::function<void(FieldVisitor&)>& fields,
                       const char* doc) = 0;

  /// An enum whose values are 0..n-1 in the order of `names`.
  template <typename E>
  void Enum(const char* key, E* value, const std::vector<const char*>& names, const char* doc) {
    int index = static_cast<int>(*value);
    Choice(key, &index, names, doc);
    *value = static_cast<E>(index);
  }
};

using FieldList = std::function<void(FieldVisitor&)>;

/// Where each key of a loaded file stood, for messages about values that are only wrong
/// together (checked after loading).
class SourceMap {
 public:
  explicit SourceMap(std::string file = "") : file_(std::move(file)) {}
  const std::string& file() const { return file_; }
  /// 1-based line of a dotted key, or 0 when the key was not in the file (a default).
  int LineOf(const std::string& key) const;
  void Record(const std::string& key, int line) { lines_[key] = line; }

 private:
  std::string file_;
  std::map<std::string, int> lines_;
};

/// Reads `file` (through ReadDocument, yaml_document.h) and applies it to `fields`. Throws
/// InputError (missing, unreadable or non-regular file, YAML syntax error, a key given twice,
/// a second document, unknown key, wrong type, value out of range). Each item of a cell list is
/// recorded as `key[i]`.
SourceMap LoadFile(const std::string& file, const FieldList& fields);
/// Same for YAML text; `name` is used as the file name in messages.
SourceMap LoadText(const std::string& text, const std::string& name, const FieldList& fields);

/// YAML text of every field, with each field's meaning, unit and range as a comment.
std::string Save(const FieldList& fields);

/// Markdown table rows: dotted key, default, unit, allowed range, meaning.
std::string Describe(const FieldList& fields);

/// Every dotted key the fields define ("tray.pitch_mm"), sections apart.
std::vector<std::string> Keys(const FieldList& fields);

/// `text` (a YAML map) with the dotted `key` set to `value` (YAML text: "15", "[1, 2, 3]"),
/// the sections on the way created where missing. Comments are not kept. Throws InputError
/// naming `name` when `text` or `value` is not one YAML document without repeated keys, or a
/// section on the way is not a map.
std::string Override(const std::string& text, const std::string& name, const std::string& key,
                     const std::string& value);

/// What is wrong with one field: its dotted key and why. Empty (false) when nothing is.
struct FieldError {
  std::string key;  ///< dotted, as a scene file writes it: "icp.max_iterations"
  std::string why;  ///< "0 is out of range; allowed [1, 10000]"
  explicit operator bool() const { return !key.empty(); }
  std::string Message() const { return key + ": " + why; }
};

/// The first field whose value in memory lies outside the range its field list allows (the
/// range of the schema table, compared in file units), is not finite, or names no choice; empty
/// when every field is valid. This is how options built in code, not read from a file, are
/// checked against the same ranges the loader applies. `prefix` is put before every key.
FieldError CheckRanges(const FieldList& fields, const std::string& prefix = "");

/// Throws std::invalid_argument "what: key: why" when `error` is set: options built in code that
/// their Validate refuses, a caller's error rather than traytwin's.
void ThrowIfInvalid(const FieldError& error, const std::string& what);

/// CheckRanges over the field list of `options`, any struct with `Fields` (a copy is visited,
/// for `Fields` takes pointers to write through).
template <typename Options>
FieldError CheckFields(const Options& options, const std::string& prefix = "") {
  Options copy = options;
  return CheckRanges([&copy](FieldVisitor& v) { copy.Fields(v); }, prefix);
}

/// Shortest decimal text that reads back as exactly `value`.
std::string FormatNumber(double value);

}  // namespace traytwin::yaml

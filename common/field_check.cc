// The field lists' ranges applied to values in memory (yaml_fields.h, CheckRanges).

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "common/yaml_fields.h"

namespace traytwin::yaml {
namespace {

// Values converted to file units and back are not always exact (132 deg in radians and back
// reads 132.00000000000003), so a bound holds to a relative 1e-9: far below any meaningful
// difference, far above a round trip's rounding.
bool Within(double v, Range r) {
  const double lo_slack = 1e-9 * std::max(1.0, std::fabs(r.lo));
  const double hi_slack = 1e-9 * std::max(1.0, std::fabs(r.hi));
  return v >= r.lo - lo_slack && v <= r.hi + hi_slack;
}

// A value in file units as a message shows it: 12 significant digits, so that what the unit
// conversion added (30 deg reads 29.999999999999996) does not show.
std::string Shown(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.12g", v);
  return std::isfinite(v) ? FormatNumber(std::strtod(buf, nullptr)) : FormatNumber(v);
}

class RangeChecker : public FieldVisitor {
 public:
  explicit RangeChecker(std::string prefix) : prefix_(std::move(prefix)) {}
  const FieldError& error() const { return error_; }

  void Number(const char* key, double* value, Unit unit, Range range, const char*) override {
    Check(key, *value, unit, range);
  }
  void Integer(const char* key, int* value, Range range, const char*) override {
    Check(key, *value, Unit::kNone, range);
  }
  void AutoNumber(const char* key, std::optional<double>* value, Unit unit, Range range,
                  const char*) override {
    if (*value) Check(key, **value, unit, range);
  }
  void AutoInteger(const char* key, std::optional<int>* value, Range range, const char*) override {
    if (*value) Check(key, **value, Unit::kNone, range);
  }
  void Flag(const char*, bool*, const char*) override {}
  void Text(const char*, std::string*, const char*) override {}
  void Choice(const char* key, int* value, const std::vector<const char*>& names,
              const char*) override {
    if (error_ || (*value >= 0 && *value < static_cast<int>(names.size()))) return;
    std::string allowed;
    for (const char* name : names) allowed += (allowed.empty() ? "" : ", ") + std::string(name);
    error_ = {Join(key),
              "value " + std::to_string(*value) + " names no choice; allowed: " + allowed};
  }
  void Vector3(const char* key, Eigen::Vector3d* value, Unit unit, Range range,
               const char*) override {
    for (int i = 0; i < 3; ++i) Check(key, (*value)[i], unit, range, "[" + std::to_string(i) + "]");
  }
  void CellList(const char*, std::vector<Cell>*, const char*) override {}
  void Section(const char* key, const std::function<void(FieldVisitor&)>& fields,
               const char*) override {
    if (error_) return;
    RangeChecker child(Join(key));
    fields(child);
    error_ = child.error();
  }

 private:
  std::string Join(const char* key) const {
    return prefix_.empty() ? std::string(key) : prefix_ + "." + key;
  }

  void Check(const char* key, double si, Unit unit, Range range, const std::string& index = "") {
    if (error_) return;
    const double v = si * PerSi(unit);
    if (!std::isfinite(v)) {
      error_ = {Join(key) + index, "expected a finite number, got " + Shown(v)};
    } else if (!Within(v, range)) {
      error_ = {Join(key) + index,
                Shown(v) + " is out of range; allowed " + RangeText(range, unit)};
    }
  }

  std::string prefix_;
  FieldError error_;
};

}  // namespace

FieldError CheckRanges(const FieldList& fields, const std::string& prefix) {
  RangeChecker checker(prefix);
  fields(checker);
  return checker.error();
}

void ThrowIfInvalid(const FieldError& error, const std::string& what) {
  if (error) throw std::invalid_argument(what + ": " + error.Message());
}

}  // namespace traytwin::yaml

#include "common/yaml_fields.h"

// Units and numbers as the files write them: each unit's name and factor from SI, a range in
// the file's unit, and the shortest decimal that reads back as the same double.

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "common/units.h"

namespace traytwin::yaml {

std::string RangeText(Range r, Unit unit) {
  std::string text = "[" + FormatNumber(r.lo) + ", " + FormatNumber(r.hi) + "]";
  if (unit != Unit::kNone) text += std::string(" ") + UnitName(unit);
  return text;
}

double PerSi(Unit unit) {
  switch (unit) {
    case Unit::kNone:
    case Unit::kSecond:
    case Unit::kPixel:
      return 1.0;
    case Unit::kMm2:
      return 1e6;
    case Unit::kMm:
    case Unit::kGram:
    case Unit::kMs:
    case Unit::kMmPerS:
    case Unit::kMmPerS2:
      return 1000.0;
    case Unit::kDeg:
    case Unit::kDegPerS:
    case Unit::kDegPerS2:
      return 180.0 / kPi;
  }
  return 1.0;
}

const char* UnitName(Unit unit) {
  switch (unit) {
    case Unit::kNone:
      return "";
    case Unit::kMm:
      return "mm";
    case Unit::kMm2:
      return "mm^2";
    case Unit::kDeg:
      return "deg";
    case Unit::kGram:
      return "g";
    case Unit::kMs:
      return "ms";
    case Unit::kSecond:
      return "s";
    case Unit::kPixel:
      return "px";
    case Unit::kMmPerS:
      return "mm/s";
    case Unit::kDegPerS:
      return "deg/s";
    case Unit::kMmPerS2:
      return "mm/s^2";
    case Unit::kDegPerS2:
      return "deg/s^2";
  }
  return "";
}

std::string FormatNumber(double value) {
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  // plain decimals for the magnitudes scenes use, exponents only beyond them
  const bool plain = value == 0 || (std::fabs(value) >= 1e-5 && std::fabs(value) < 1e15);
  char buf[40];
  for (int precision = 1; precision <= 17; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, value);
    if (plain && std::strchr(buf, 'e')) continue;
    if (std::strtod(buf, nullptr) == value) break;
  }
  return buf;
}

}  // namespace traytwin::yaml

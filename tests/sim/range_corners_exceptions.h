#pragma once
// The corners of the scene schema's ranges that do not work, and why (range_corners_test.cc runs
// every corner and holds each of these to its reason).

#include <map>
#include <string>

namespace traytwin::sim::range_corners {

// What a corner is allowed to do instead of working: be refused at load with a message that
// holds `why`, or run and settle, and have parts not picked, each for a reason that holds it
// (every other part picked).
enum class Instead { kRefusedAtLoad, kNotPicked };
struct Exception {
  Instead instead;
  std::string why;
};

// The corners that do not work, and why. Refusals at load name the relation that a value at
// the end of its own range breaks with the defaults of the others (the cell's geometry, reach,
// view, physics); perception refusals are options set past what any frame of the cell gives.
const std::map<std::string, Exception>& Exceptions();

}  // namespace traytwin::sim::range_corners

#include "common/lean.h"

#include <cmath>

namespace traytwin {

double MaxLean(double hole_radius, double hole_depth, double part_radius, double rim_gap) {
  auto slack = [&](double t) {
    return 2 * hole_radius - rim_gap - hole_depth * std::tan(t) - 2 * part_radius * std::cos(t);
  };
  if (slack(0.0) <= 0) return 0.0;
  // slack falls with t while depth / cos^2(t) > part diameter * sin(t): true for any hole
  // deeper than the part's radius
  double lo = 0.0, hi = 1.2;
  if (slack(hi) > 0) return hi;
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    (slack(mid) > 0 ? lo : hi) = mid;
  }
  return lo;
}

}  // namespace traytwin

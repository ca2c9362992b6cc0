#pragma once
/// The unit constants, written once. Inside traytwin every quantity is SI (metres, radians,
/// seconds); millimetres and degrees appear only at the I/O boundaries, in keys named so
/// (`opening_mm`, `tilt_deg`).

namespace traytwin {

inline constexpr double kPi = 3.14159265358979323846;
/// Degrees to radians: `12 * kRadPerDeg`.
inline constexpr double kRadPerDeg = kPi / 180;
/// Radians to degrees: `angle * kDegPerRad`.
inline constexpr double kDegPerRad = 180 / kPi;

}  // namespace traytwin

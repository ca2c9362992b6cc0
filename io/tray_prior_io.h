#pragma once
/// Reading and writing tray.json, the calibrated hole array of perception/tray_prior.h.
#include <string>

#include "perception/tray_prior.h"

namespace traytwin::io {

/// Reads tray.json. Throws InputError naming the file and the dotted key (`holes[3].row`) with
/// the allowed range for anything missing or impossible: rows and cols in [1, kMaxTraySide],
/// pitch in (0, 1] m, hole_diameter in (0, pitch), hole_depth in (0, 1] m (and below the
/// thickness when one is given), margin and thickness in [0, 1] m, every hole inside the tray,
/// listed once, rows x cols of them, finite numbers and a rigid X_WT.
perception::TrayPrior ReadTrayPrior(const std::string& path);
void WriteTrayPrior(const std::string& path, const perception::TrayPrior& tray);

}  // namespace traytwin::io

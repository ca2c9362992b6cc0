#pragma once
/// Reading and writing gt.json, the simulator's ground truth of perception/ground_truth.h.
#include <nlohmann/json.hpp>
#include <string>

#include "perception/ground_truth.h"
#include "perception/tray_prior.h"

namespace traytwin::io {

/// Reads gt.json. Throws InputError naming the file and the dotted key (`parts[3].hole`) with
/// what is allowed, for anything missing or impossible: a hole outside `tray` (when given; any
/// row and column below kMaxTraySide otherwise) or listed twice, a mask id outside [1, 65535]
/// or given twice, a pose that is not rigid, an axis that is not a unit vector, a tilt outside
/// [0, 180] deg, a visible fraction outside [0, 1], a box that is not one.
perception::GroundTruth ReadGroundTruth(const std::string& path,
                                        const perception::TrayPrior* tray = nullptr);
/// The content of gt.json.
nlohmann::json GroundTruthJson(const perception::GroundTruth& gt);
void WriteGroundTruth(const std::string& path, const perception::GroundTruth& gt);

}  // namespace traytwin::io

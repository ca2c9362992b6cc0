#pragma once
/// The results of one tray run as JSON: the `results.json` that `traytwin run` writes, and the
/// compact record of one configuration that `traytwin stress` and `traytwin sweep` append to
/// `results.jsonl`. README.md documents both.

#include <array>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "sim/scene.h"
#include "sim/tray_run.h"

namespace traytwin::apps {

/// [row, col].
nlohmann::json HoleJson(const std::array<int, 2>& hole);

/// `median`, `p95` and `max` of `values` times `scale`; null when empty.
nlohmann::json SpreadJson(std::vector<double> values, double scale);

/// Counts, failures by reason, perception errors, cycle and motion times. Wall-clock times are
/// left out (they differ run to run): see TimingJson.
nlohmann::json SummaryJson(const sim::RunReport& rep);

/// The cell at the tray's centre as perception saw it (its depth, the sensor's noise and the
/// pixel footprint there, the pixels a part shows, the thresholds derived from them), how far
/// the frame moved the tray from its calibration, and how far the tray's world pose perception
/// used lies from the truth (`world_error_mm`/`_deg`: what a calibration error passes into
/// every grasp): `summary.perception.cell`, which campaign reports print per cell.
nlohmann::json CellFacts(const sim::RunReport& rep);

/// Wall-clock and simulated times of the run's stages.
nlohmann::json TimingJson(const sim::RunReport& rep);

/// One record per part. `compact` keeps what a report needs (hole, tilt, perception status,
/// its reason when there is one, depth points and errors, outcome, cycle time, and the detail
/// of failures); otherwise every figure of the pick, and
/// the video path from `videos` (part index to path).
nlohmann::json PartsJson(const sim::RunReport& rep, bool compact,
                         const std::map<int, std::string>& videos = {});

/// The whole results.json of `traytwin run`.
nlohmann::json RunResultsJson(const sim::RunReport& rep, const sim::Scene& scene,
                              const std::string& scene_file,
                              const std::map<int, std::string>& videos);

}  // namespace traytwin::apps

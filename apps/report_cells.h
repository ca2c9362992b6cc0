#pragma once
/// What a campaign report says about one cell, gathered from its configurations' records in
/// results.jsonl: counts and success rate, failures by reason, and why the parts were not
/// picked: the `no_grasp` failures by perception status, with the most common reason and the
/// depth points those parts had. Also the per-configuration facts a record gives in
/// `summary.perception.cell` (whatever keys it has), and which parts were picked, to compare a
/// cell with its twin part by part.

#include <array>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <tuple>
#include <vector>

namespace traytwin::apps {

/// The `no_grasp` failures of one perception status.
struct NoGraspStatus {
  long count = 0;
  /// Reason texts alike but for their figures count as one: shape -> count and first text.
  std::map<std::string, std::pair<long, std::string>> reasons;
  std::vector<double> points;  ///< depth points of each part (records that give them)
};

/// One `summary.perception.cell` key over a cell's configurations.
struct CellFact {
  double sum = 0;
  long numbers = 0;                   ///< configurations that gave a number
  std::map<std::string, long> texts;  ///< other values (as JSON text) and how often
};

struct CellStats {
  int configs = 0, errors = 0;
  long parts = 0, succeeded = 0;
  std::map<std::string, long> failures;  ///< by reason, as the records count them
  std::vector<double> grasp_error, axis_error, cycle;
  std::map<std::string, NoGraspStatus> no_grasp;  ///< by perception status
  std::map<std::string, CellFact> facts;
  /// (seed configuration, row, col) -> picked; kept only when asked (to compare with a twin).
  std::map<std::tuple<int, int, int>, bool> picked;

  /// Adds one record: `seed_config` is the configuration whose seed it ran with.
  void Add(const nlohmann::json& record, int seed_config, bool keep_picked);
  /// Succeeded / parts, NaN without parts.
  double rate() const;
  /// The 95 % Wilson interval of the rate.
  void Interval(double* lo, double* hi) const;
};

/// "no_grasp 3, slipped 1", or "-" without failures.
std::string FailuresText(const CellStats& s);

/// Markdown lines saying why the cell's parts were not picked: the failures by reason with
/// their meaning and, for `no_grasp`, by perception status (count, median depth points, the
/// most common reason, with one of its texts). Empty when every part was picked.
std::string WhyMarkdown(const CellStats& s);

/// A fact over the configurations: the mean of the numbers, or the most common other value.
std::string FactText(const CellFact& f);

/// Parts of the same trays that `a` picked and `b` did not.
long PickedOnlyBy(const CellStats& a, const CellStats& b);

/// The percentile q of `v` (nearest rank), NaN when empty.
double Percentile(std::vector<double> v, double q);

/// `v` with `digits` significant digits; empty when not finite.
std::string Num(double v, int digits = 4);

}  // namespace traytwin::apps

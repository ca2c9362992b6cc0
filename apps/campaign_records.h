#pragma once
/// The records of a campaign's results files (`results.jsonl`, `results.K-of-M.jsonl`): one JSON
/// line per finished configuration, read back under one rule that resume, merge, replay and
/// the report share.
///
/// A record is a result (`summary`, `parts`) or an error (`error`, and `error_kind`):
/// - "configuration": the configuration itself failed (an exception from its scene or run); it
///   is final, as a result is.
/// - "worker": its worker process died (a signal, an exit) with the configuration in flight.
/// - "environment": the machine failed it (no OpenGL context, out of memory, a file that could
///   not be written): nothing about the configuration.
/// Worker deaths and environment errors are retryable: a resume runs their configurations
/// again. Records written before `error_kind` existed are classed from their `error` text.
///
/// The rule, whatever the order of files and lines: a final record supersedes a retryable one
/// of its configuration; of two retryable ones the later is kept; two final records of one
/// configuration are doubled (the first is kept, and merge refuses them).

#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace traytwin::apps {

enum class RecordClass { kResult, kConfigurationError, kWorkerDeath, kEnvironmentError };

/// The `error_kind` written for an error class: "configuration", "worker" or "environment".
const char* ErrorKindName(RecordClass error_class);

/// The class of a record (a valid one: see ValidateRecord); an error without `error_kind` is
/// classed from its text.
RecordClass ClassOf(const nlohmann::json& record);

/// A worker death or an environment error: resume runs the configuration again.
bool IsRetryable(const nlohmann::json& record);

/// Checks what the report, merge and replay read of a record: `config`, `cell`, `seed`,
/// `overrides`, and `summary` and `parts` or `error`; throws InputError naming `file`, `line`
/// and the key (`parts[3].hole`).
void ValidateRecord(const nlohmann::json& record, const std::string& file, int line);

class CampaignRecords {
 public:
  /// `check`, when given, is run on every record after ValidateRecord (the campaign's own
  /// rules: a configuration and cell that exist); an InputError it throws is given the record's
  /// file and line.
  explicit CampaignRecords(std::function<void(const nlohmann::json&)> check = nullptr);

  /// Reads one results file: each line a JSON object; a line that is not one (a torn last line
  /// that a killed run left, a line cut short) is dropped and, with `repair`, a torn tail is
  /// cut from the file. A missing file holds nothing. Returns a warning naming the file and
  /// what was dropped or doubled, or "". Throws InputError for a record that fails
  /// ValidateRecord or the check, or a path that is not a regular file; IoError when it cannot
  /// be read.
  std::string Read(const std::string& path, bool repair);
  /// Every results*.jsonl file of `dir`, in name order; their warnings.
  std::vector<std::string> ReadDirectory(const std::string& dir);
  /// Adds a record (already valid) found at `file`:`line`, under the rule.
  void Add(nlohmann::json record, const std::string& file, int line);

  /// The record of each configuration that has one.
  const std::map<int, nlohmann::json>& records() const { return records_; }
  /// The configurations whose record is retryable, in order.
  std::vector<int> Retryable() const;
  /// "3 (a.jsonl:4 and b.jsonl:7)" for each final record that met another of its
  /// configuration.
  const std::vector<std::string>& doubled() const { return doubled_; }

 private:
  std::function<void(const nlohmann::json&)> check_;
  std::map<int, nlohmann::json> records_;
  std::map<int, std::string> where_;  // file:line of each kept record
  std::vector<std::string> doubled_;
};

/// The records of one results file under the rule, in configuration order (CampaignRecords::
/// Read); `warning` gets what was dropped or doubled, when there was something.
std::vector<nlohmann::json> ReadResults(const std::string& path, bool repair,
                                        std::string* warning = nullptr);

}  // namespace traytwin::apps

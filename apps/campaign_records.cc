#include "apps/campaign_records.h"

#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/errors.h"

namespace traytwin::apps {

namespace fs = std::filesystem;

namespace {

// at most a short excerpt of a bad value
std::string Excerpt(const nlohmann::json& v) {
  const std::string text = v.dump();
  return text.size() <= 40 ? text : text.substr(0, 37) + "...";
}

// The keys of one record, checked where they are read; every failure names file, line and key.
class RecordChecker {
 public:
  RecordChecker(const std::string& file, int line) : file_(file), line_(line) {}

  [[noreturn]] void Fail(const std::string& key, const std::string& message) const {
    throw InputError(file_, line_, key, message);
  }
  const nlohmann::json& Need(const nlohmann::json& j, const std::string& key,
                             const std::string& name) const {
    if (!j.contains(key)) Fail(name, "missing");
    return j[key];
  }
  long long Integer(const nlohmann::json& v, const std::string& name, long long min,
                    long long max) const {
    const bool integer = v.is_number_integer() &&
                         (v.is_number_unsigned() ? v.get<unsigned long long>() <= LLONG_MAX : true);
    if (!integer) Fail(name, "expected a whole number, got " + Excerpt(v));
    const long long x = v.get<long long>();
    if (x < min || x > max) {
      Fail(name, std::to_string(x) + " is out of range; allowed [" + std::to_string(min) + ", " +
                     std::to_string(max) + "]");
    }
    return x;
  }
  void Number(const nlohmann::json& v, const std::string& name, bool or_null) const {
    if (!v.is_number() && !(or_null && v.is_null())) {
      Fail(name,
           std::string("expected a number") + (or_null ? " or null" : "") + ", got " + Excerpt(v));
    }
  }
  void Type(const nlohmann::json& v, const std::string& name, bool ok, const char* what) const {
    if (!ok) Fail(name, std::string("expected ") + what + ", got " + Excerpt(v));
  }
  // an optional key of `j`, when present, of the type `ok` tells
  void Optional(const nlohmann::json& j, const std::string& key, const std::string& name,
                bool (nlohmann::json::*ok)() const noexcept, const char* what) const {
    if (j.contains(key)) Type(j[key], name, (j[key].*ok)(), what);
  }

 private:
  const std::string& file_;
  int line_;
};

void ValidateSummary(const nlohmann::json& r, const RecordChecker& c) {
  const nlohmann::json& s = c.Need(r, "summary", "summary");
  c.Type(s, "summary", s.is_object(), "an object");
  const long long parts =
      c.Integer(c.Need(s, "parts", "summary.parts"), "summary.parts", 0, INT_MAX);
  c.Integer(c.Need(s, "succeeded", "summary.succeeded"), "summary.succeeded", 0, parts);
  c.Number(c.Need(s, "success_rate", "summary.success_rate"), "summary.success_rate", false);
  const nlohmann::json& failures = c.Need(s, "failures", "summary.failures");
  c.Type(failures, "summary.failures", failures.is_object(), "an object of reason: count");
  for (const auto& [reason, n] : failures.items())
    c.Integer(n, "summary.failures." + reason, 0, INT_MAX);

  const nlohmann::json& list = c.Need(r, "parts", "parts");
  c.Type(list, "parts", list.is_array(), "an array");
  for (size_t i = 0; i < list.size(); ++i) {
    const nlohmann::json& p = list[i];
    const std::string at = "parts[" + std::to_string(i) + "]";
    c.Type(p, at, p.is_object(), "an object");
    const nlohmann::json& hole = c.Need(p, "hole", at + ".hole");
    c.Type(hole, at + ".hole", hole.is_array() && hole.size() == 2, "[row, col]");
    for (const auto& k : hole) c.Integer(k, at + ".hole", 0, INT_MAX);
    c.Number(c.Need(p, "tilt_deg", at + ".tilt_deg"), at + ".tilt_deg", false);
    const nlohmann::json& success = c.Need(p, "success", at + ".success");
    c.Type(success, at + ".success", success.is_boolean(), "true or false");
    const nlohmann::json& reason = c.Need(p, "reason", at + ".reason");
    c.Type(reason, at + ".reason", reason.is_string(), "a text");
    for (const char* key : {"grasp_error_mm", "axis_error_deg", "cycle_time_s"}) {
      c.Number(c.Need(p, key, at + "." + key), at + "." + key, true);
    }
    for (const char* key : {"perception_status", "perception_reason", "detail"}) {
      c.Optional(p, key, at + "." + key, &nlohmann::json::is_string, "a text");
    }
    if (p.contains("points")) c.Integer(p["points"], at + ".points", 0, INT_MAX);
  }
}

}  // namespace

const char* ErrorKindName(RecordClass error_class) {
  switch (error_class) {
    case RecordClass::kConfigurationError:
      return "configuration";
    case RecordClass::kWorkerDeath:
      return "worker";
    case RecordClass::kEnvironmentError:
      return "environment";
    case RecordClass::kResult:
      break;
  }
  return "";
}

RecordClass ClassOf(const nlohmann::json& record) {
  if (!record.contains("error")) return RecordClass::kResult;
  if (record.contains("error_kind")) {
    for (RecordClass k : {RecordClass::kConfigurationError, RecordClass::kWorkerDeath,
                          RecordClass::kEnvironmentError}) {
      if (record["error_kind"] == ErrorKindName(k)) return k;
    }
  }
  // a record written before error_kind: its text says what it was
  const std::string text = record["error"].is_string() ? record["error"].get<std::string>() : "";
  for (const char* head : {"worker died", "worker exited", "worker vanished"}) {
    if (text.rfind(head, 0) == 0) return RecordClass::kWorkerDeath;
  }
  for (const char* sign :
       {"OpenGL", "TRAYTWIN_GL", "EGL", "OSMesa", "bad_alloc", "out of memory",
        "Cannot allocate memory", "No space left on device", "the worker's record"}) {
    if (text.find(sign) != std::string::npos) return RecordClass::kEnvironmentError;
  }
  return RecordClass::kConfigurationError;
}

bool IsRetryable(const nlohmann::json& record) {
  const RecordClass k = ClassOf(record);
  return k == RecordClass::kWorkerDeath || k == RecordClass::kEnvironmentError;
}

void ValidateRecord(const nlohmann::json& r, const std::string& file, int line) {
  const RecordChecker c(file, line);
  c.Type(r, "", r.is_object(), "a JSON object");
  c.Integer(c.Need(r, "config", "config"), "config", 0, INT_MAX);
  c.Integer(c.Need(r, "cell", "cell"), "cell", 0, INT_MAX);
  c.Integer(c.Need(r, "seed", "seed"), "seed", LLONG_MIN, LLONG_MAX);
  const nlohmann::json& overrides = c.Need(r, "overrides", "overrides");
  c.Type(overrides, "overrides", overrides.is_object(), "an object of scene key: value");
  for (const auto& [key, value] : overrides.items())
    c.Type(value, "overrides." + key, value.is_string(), "a text");
  if (r.contains("twin_of")) c.Integer(r["twin_of"], "twin_of", 0, INT_MAX);
  if (!r.contains("error")) {
    if (r.contains("error_kind")) c.Fail("error_kind", "given without an error");
    ValidateSummary(r, c);
    return;
  }
  c.Type(r["error"], "error", r["error"].is_string(), "a text");
  if (r.contains("error_kind")) {
    const nlohmann::json& kind = r["error_kind"];
    if (kind != "configuration" && kind != "worker" && kind != "environment") {
      c.Fail("error_kind", Excerpt(kind) + " is not one of: configuration, worker, environment");
    }
  }
}

CampaignRecords::CampaignRecords(std::function<void(const nlohmann::json&)> check)
    : check_(std::move(check)) {}

std::string CampaignRecords::Read(const std::string& path, bool repair) {
  struct stat st;
  if (stat(path.c_str(), &st) != 0) {
    if (errno == ENOENT) return "";
    throw IoError(path, "cannot examine the results file", errno);
  }
  if (!S_ISREG(st.st_mode))
    throw InputError(path, 0, "", "is not a regular file; results are kept in one");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path, "cannot open the results file", errno);
  std::stringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw IoError(path, "cannot read the results file", errno);
  const std::string text = ss.str();
  const size_t doubled_before = doubled_.size();
  size_t pos = 0, good_end = 0;
  int torn = 0, line = 0;
  while (pos < text.size()) {
    ++line;
    const size_t nl = text.find('\n', pos);
    const bool complete = nl != std::string::npos;
    const std::string_view view(text.data() + pos, (complete ? nl : text.size()) - pos);
    pos = complete ? nl + 1 : text.size();
    if (view.empty()) continue;
    nlohmann::json j = nlohmann::json::parse(view.begin(), view.end(), nullptr, false);
    if (!complete || j.is_discarded() || !j.is_object()) {
      ++torn;
      continue;
    }
    ValidateRecord(j, path, line);
    if (check_) {
      try {
        check_(j);
      } catch (const InputError& e) {
        throw InputError(path, line, e.key(), e.message());
      }
    }
    good_end = pos;
    Add(std::move(j), path, line);
  }
  if (torn && repair && good_end < text.size()) {
    // only a torn tail is cut (what a kill or a full disk leaves); the good lines stay as they are
    std::error_code ec;
    fs::resize_file(path, good_end, ec);
    if (ec) throw IoError(path, "cannot cut its torn last line", ec.value());
  }
  const size_t doubled = doubled_.size() - doubled_before;
  if (!torn && !doubled) return "";
  return path + ": " + std::to_string(torn) + " torn or unreadable line(s) dropped, " +
         std::to_string(doubled) + " repeated configuration(s) ignored";
}

std::vector<std::string> CampaignRecords::ReadDirectory(const std::string& dir) {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("results", 0) == 0 && e.path().extension() == ".jsonl")
      files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  std::vector<std::string> warnings;
  for (const fs::path& f : files) {
    std::string w = Read(f.string(), false);
    if (!w.empty()) warnings.push_back(std::move(w));
  }
  return warnings;
}

void CampaignRecords::Add(nlohmann::json record, const std::string& file, int line) {
  const int config = record["config"].get<int>();
  const std::string where = file + ":" + std::to_string(line);
  const auto it = records_.find(config);
  if (it == records_.end()) {
    records_.emplace(config, std::move(record));
    where_[config] = where;
    return;
  }
  const bool kept_final = !IsRetryable(it->second), final = !IsRetryable(record);
  if (kept_final && final) {
    doubled_.push_back(std::to_string(config) + " (" + where_[config] + " and " + where + ")");
    return;
  }
  if (kept_final) return;  // a retryable record never replaces a final one
  it->second = std::move(record);
  where_[config] = where;
}

std::vector<int> CampaignRecords::Retryable() const {
  std::vector<int> out;
  for (const auto& [config, r] : records_) {
    if (IsRetryable(r)) out.push_back(config);
  }
  return out;
}

std::vector<nlohmann::json> ReadResults(const std::string& path, bool repair,
                                        std::string* warning) {
  CampaignRecords set;
  const std::string w = set.Read(path, repair);
  if (warning && !w.empty()) *warning = w;
  std::vector<nlohmann::json> out;
  for (const auto& [config, r] : set.records()) out.push_back(r);
  return out;
}

}  // namespace traytwin::apps

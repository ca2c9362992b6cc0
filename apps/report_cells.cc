#include "apps/report_cells.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>

#include "apps/report.h"
#include "sim/pick.h"

namespace traytwin::apps {

namespace {

// the text with every number replaced by '#': reasons that differ only in figures are alike
std::string Shape(const std::string& text) {
  std::string out;
  for (size_t i = 0; i < text.size();) {
    if (std::isdigit(static_cast<unsigned char>(text[i]))) {
      while (i < text.size() &&
             (std::isdigit(static_cast<unsigned char>(text[i])) || text[i] == '.'))
        ++i;
      out += '#';
    } else {
      out += text[i++];
    }
  }
  return out;
}

// the perception reason of a failed part; records made before they carried it have it only in
// the detail, "perception: <status>: <reason>"
std::string PerceptionReason(const nlohmann::json& part, const std::string& status) {
  if (part.contains("perception_reason")) return part["perception_reason"];
  const std::string detail = part.value("detail", "");
  const std::string head = "perception: " + status + ": ";
  return detail.rfind(head, 0) == 0 ? detail.substr(head.size()) : "";
}

// every number, text or flag under `j`, nested objects' keys joined with '.'
void AddFacts(const nlohmann::json& j, const std::string& prefix,
              std::map<std::string, CellFact>* facts) {
  for (const auto& [key, value] : j.items()) {
    const std::string name = prefix + key;
    if (value.is_object()) {
      AddFacts(value, name + ".", facts);
    } else if (value.is_number()) {
      (*facts)[name].sum += value.get<double>();
      ++(*facts)[name].numbers;
    } else if (!value.is_null()) {
      ++(*facts)[name].texts[value.is_string() ? value.get<std::string>() : value.dump()];
    }
  }
}

const char* MeaningOf(const std::string& reason) {
  for (int f = 1; f < sim::kNumPickFailures; ++f) {
    if (reason == sim::FailureName(static_cast<sim::PickFailure>(f))) {
      return sim::FailureMeaning(static_cast<sim::PickFailure>(f));
    }
  }
  return "";
}

template <typename Map, typename Count>
std::vector<typename Map::const_iterator> ByCount(const Map& map, Count count) {
  std::vector<typename Map::const_iterator> out;
  for (auto it = map.begin(); it != map.end(); ++it) out.push_back(it);
  std::stable_sort(out.begin(), out.end(),
                   [&](const auto& a, const auto& b) { return count(*a) > count(*b); });
  return out;
}

}  // namespace

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(std::lround(q * (v.size() - 1)))];
}

std::string Num(double v, int digits) {
  if (!std::isfinite(v)) return "";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

void CellStats::Add(const nlohmann::json& r, int seed_config, bool keep_picked) {
  ++configs;
  if (r.contains("error")) {
    ++errors;
    return;
  }
  const auto& sum = r["summary"];
  parts += sum["parts"].get<long>();
  succeeded += sum["succeeded"].get<long>();
  for (const auto& [reason, n] : sum["failures"].items()) failures[reason] += n.get<long>();
  if (sum.contains("perception") && sum["perception"].contains("cell") &&
      sum["perception"]["cell"].is_object()) {
    AddFacts(sum["perception"]["cell"], "", &facts);
  }
  for (const auto& p : r["parts"]) {
    if (!p["grasp_error_mm"].is_null()) grasp_error.push_back(p["grasp_error_mm"]);
    if (!p["axis_error_deg"].is_null()) axis_error.push_back(p["axis_error_deg"]);
    if (!p["cycle_time_s"].is_null()) cycle.push_back(p["cycle_time_s"]);
    if (keep_picked)
      picked[{seed_config, p["hole"][0].get<int>(), p["hole"][1].get<int>()}] =
          p["success"].get<bool>();
    if (p["reason"] != "no_grasp") continue;
    const std::string status = p.value("perception_status", "");
    NoGraspStatus& g = no_grasp[status];
    ++g.count;
    const std::string reason = PerceptionReason(p, status);
    auto& [n, example] = g.reasons[Shape(reason)];
    if (n++ == 0) example = reason;
    if (p.contains("points")) g.points.push_back(p["points"]);
  }
}

double CellStats::rate() const { return parts ? static_cast<double>(succeeded) / parts : NAN; }

void CellStats::Interval(double* lo, double* hi) const { WilsonInterval(succeeded, parts, lo, hi); }

std::string FailuresText(const CellStats& s) {
  std::string text;
  for (const auto& it : ByCount(s.failures, [](const auto& kv) { return kv.second; })) {
    if (it->second)
      text += (text.empty() ? "" : ", ") + it->first + " " + std::to_string(it->second);
  }
  return text.empty() ? "-" : text;
}

std::string WhyMarkdown(const CellStats& s) {
  std::string md;
  for (const auto& f : ByCount(s.failures, [](const auto& kv) { return kv.second; })) {
    if (!f->second) continue;
    md += "- `" + f->first + "` " + std::to_string(f->second) + ": " + MeaningOf(f->first) + "\n";
    if (f->first != "no_grasp") continue;
    for (const auto& g : ByCount(s.no_grasp, [](const auto& kv) { return kv.second.count; })) {
      const NoGraspStatus& st = g->second;
      md += "  - " + (g->first.empty() ? std::string("status not recorded") : g->first) + ": " +
            std::to_string(st.count);
      if (!st.points.empty()) md += ", median " + Num(Percentile(st.points, 0.5)) + " depth points";
      const auto common = ByCount(st.reasons, [](const auto& kv) { return kv.second.first; });
      if (!common.empty() && !common.front()->second.second.empty()) {
        md += "; most common reason (" + std::to_string(common.front()->second.first) + " of " +
              std::to_string(st.count) + "), for example \"" + common.front()->second.second + "\"";
      }
      md += "\n";
    }
  }
  return md;
}

std::string FactText(const CellFact& f) {
  if (f.numbers) return Num(f.sum / f.numbers);
  const auto common = ByCount(f.texts, [](const auto& kv) { return kv.second; });
  return common.empty() ? "" : common.front()->first;
}

long PickedOnlyBy(const CellStats& a, const CellStats& b) {
  long n = 0;
  for (const auto& [part, picked] : a.picked) {
    const auto other = b.picked.find(part);
    if (picked && other != b.picked.end() && !other->second) ++n;
  }
  return n;
}

}  // namespace traytwin::apps

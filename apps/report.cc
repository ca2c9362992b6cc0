#include "apps/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <numeric>
#include <sstream>
#include <vector>

#include "apps/campaign.h"
#include "apps/commands.h"
#include "perception/json_io.h"
#include "sim/pick.h"

namespace traytwin::apps {

namespace fs = std::filesystem;

namespace {

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(std::lround(q * (v.size() - 1)))];
}

std::string Num(double v, int digits = 4) {
  if (!std::isfinite(v)) return "";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char ch : s) out += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return out + "\"";
}

struct CellStats {
  int configs = 0, errors = 0;
  long parts = 0, succeeded = 0;
  std::map<std::string, long> failures;
  std::vector<double> grasp_error, axis_error, cycle;
};

}  // namespace

void WilsonInterval(long s, long n, double* lo, double* hi) {
  if (n <= 0) {
    *lo = 0;
    *hi = 1;
    return;
  }
  const double z = 1.959963984540054, p = static_cast<double>(s) / n, z2n = z * z / n;
  const double centre = (p + z2n / 2) / (1 + z2n);
  const double half = z * std::sqrt(p * (1 - p) / n + z2n / (4 * n)) / (1 + z2n);
  *lo = std::max(0.0, centre - half);
  *hi = std::min(1.0, centre + half);
}

int WriteReport(const std::string& dir, bool plots) {
  const Campaign c = ReadCampaign(dir);
  std::map<int, nlohmann::json> records;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("results", 0) != 0 || e.path().extension() != ".jsonl") continue;
    for (nlohmann::json& r : ReadResults(e.path().string(), false)) records.emplace(r["config"].get<int>(), r);
  }
  std::vector<CellStats> cells(c.cells.size());
  std::vector<std::string> reasons;
  for (int f = 1; f < sim::kNumPickFailures; ++f) reasons.push_back(sim::FailureName(static_cast<sim::PickFailure>(f)));

  std::ostringstream parts_csv;
  parts_csv << "config,seed,cell";
  for (const auto& k : c.swept_keys) parts_csv << "," << k;
  parts_csv << ",row,col,tilt_deg,success,reason,grasp_error_mm,axis_error_deg,cycle_time_s\n";
  struct Worst {
    double rate;
    int config;
    std::string what;
  };
  std::vector<Worst> worst;
  for (const auto& [config, r] : records) {
    CellStats& s = cells.at(r["cell"].get<int>());
    ++s.configs;
    if (r.contains("error")) {
      ++s.errors;
      worst.push_back({-1, config, "error: " + r["error"].get<std::string>()});
      continue;
    }
    const auto& sum = r["summary"];
    s.parts += sum["parts"].get<long>();
    s.succeeded += sum["succeeded"].get<long>();
    for (const auto& [reason, n] : sum["failures"].items()) s.failures[reason] += n.get<long>();
    const double rate = sum["success_rate"];
    std::map<std::string, int> why;
    for (const auto& p : r["parts"]) {
      if (!p["grasp_error_mm"].is_null()) s.grasp_error.push_back(p["grasp_error_mm"]);
      if (!p["axis_error_deg"].is_null()) s.axis_error.push_back(p["axis_error_deg"]);
      if (!p["cycle_time_s"].is_null()) s.cycle.push_back(p["cycle_time_s"]);
      if (!p["success"].get<bool>()) ++why[p["reason"].get<std::string>()];
      parts_csv << config << "," << r["seed"] << "," << r["cell"];
      for (const auto& k : c.swept_keys) parts_csv << "," << CsvField(r["overrides"].value(k, ""));
      parts_csv << "," << p["hole"][0] << "," << p["hole"][1] << "," << Num(p["tilt_deg"].get<double>(), 5) << ","
                << (p["success"].get<bool>() ? 1 : 0) << "," << p["reason"].get<std::string>() << ","
                << (p["grasp_error_mm"].is_null() ? "" : Num(p["grasp_error_mm"].get<double>(), 5)) << ","
                << (p["axis_error_deg"].is_null() ? "" : Num(p["axis_error_deg"].get<double>(), 5)) << ","
                << (p["cycle_time_s"].is_null() ? "" : Num(p["cycle_time_s"].get<double>(), 5)) << "\n";
    }
    std::string what = Num(100 * rate, 4) + " %";
    for (const auto& [reason, n] : why) what += ", " + reason + " " + std::to_string(n);
    worst.push_back({rate, config, what});
  }

  std::ostringstream summary;
  summary << "cell";
  for (const auto& k : c.swept_keys) summary << "," << k;
  summary << ",configs,errors,parts,succeeded,success_rate,ci95_lo,ci95_hi";
  for (const auto& r : reasons) summary << "," << r;
  summary << ",grasp_error_mm_p50,grasp_error_mm_p95,axis_error_deg_p50,axis_error_deg_p95,cycle_time_mean_s\n";
  std::ostringstream table;
  table << "| cell |";
  for (const auto& k : c.swept_keys) table << " " << k << " |";
  table << " configs | success | 95 % interval | failures | grasp error p50 / p95 mm | axis p50 / p95 deg |\n|---|";
  for (size_t k = 0; k < c.swept_keys.size(); ++k) table << "---|";
  table << "---|---|---|---|---|---|\n";
  for (size_t i = 0; i < cells.size(); ++i) {
    const CellStats& s = cells[i];
    double lo, hi;
    WilsonInterval(s.succeeded, s.parts, &lo, &hi);
    const double rate = s.parts ? static_cast<double>(s.succeeded) / s.parts : NAN;
    const double cycle_mean = s.cycle.empty() ? NAN : std::accumulate(s.cycle.begin(), s.cycle.end(), 0.0) / s.cycle.size();
    summary << i;
    table << "| " << i << " |";
    for (const std::string& key : c.swept_keys) {
      std::string value;
      for (const auto& o : c.cells[i].overrides) {
        if (o.key == key) value = o.value;
      }
      summary << "," << CsvField(value);
      table << " " << value << " |";
    }
    summary << "," << s.configs << "," << s.errors << "," << s.parts << "," << s.succeeded << "," << Num(rate, 6)
            << "," << Num(lo, 6) << "," << Num(hi, 6);
    std::string failures;
    for (const auto& r : reasons) {
      const long n = s.failures.count(r) ? s.failures.at(r) : 0;
      summary << "," << n;
      if (n) failures += (failures.empty() ? "" : ", ") + r + " " + std::to_string(n);
    }
    summary << "," << Num(Percentile(s.grasp_error, 0.5)) << "," << Num(Percentile(s.grasp_error, 0.95)) << ","
            << Num(Percentile(s.axis_error, 0.5)) << "," << Num(Percentile(s.axis_error, 0.95)) << ","
            << Num(cycle_mean) << "\n";
    table << " " << s.configs << (s.errors ? " (" + std::to_string(s.errors) + " errors)" : "") << " | "
          << Num(100 * rate, 4) << " % | " << Num(100 * lo, 4) << "-" << Num(100 * hi, 4) << " % | "
          << (failures.empty() ? "-" : failures) << " | " << Num(Percentile(s.grasp_error, 0.5), 3) << " / "
          << Num(Percentile(s.grasp_error, 0.95), 3) << " | " << Num(Percentile(s.axis_error, 0.5), 3) << " / "
          << Num(Percentile(s.axis_error, 0.95), 3) << " |\n";
  }
  perception::WriteFileAtomically((fs::path(dir) / "summary.csv").string(), summary.str());
  perception::WriteFileAtomically((fs::path(dir) / "parts.csv").string(), parts_csv.str());

  std::string plot_note;
  std::vector<std::string> images;
  if (plots) {
    const std::string script = std::string(TRAYTWIN_SOURCE_DIR) + "/scripts/plot_report.py";
    // Debian's interpreter, the one python3-matplotlib is installed for
    const std::string python = fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
    const std::string cmd = python + " '" + script + "' '" + dir + "'";
    const int rc = std::system(cmd.c_str());
    if (rc != 0) plot_note = "The plots were not drawn (`" + cmd + "` failed; it needs python3-matplotlib).\n\n";
    for (const char* png : {"success_vs_tilt.png", "errors.png", "heatmap.png"}) {
      if (fs::exists(fs::path(dir) / png)) images.push_back(png);
    }
  }
  std::sort(worst.begin(), worst.end(), [](const Worst& a, const Worst& b) {
    return a.rate != b.rate ? a.rate < b.rate : a.config < b.config;
  });
  std::ostringstream md;
  md << "# traytwin " << c.kind << ": " << c.source << "\n\n"
     << records.size() << " of " << c.size() << " configurations (" << c.cells.size() << " cell(s) x "
     << c.configs_per_cell << "), " << c.scorer << " scorer, base seed " << c.base_seed << ".\n\n"
     << table.str() << "\nPer cell: `summary.csv`; per part: `parts.csv`.\n\n" << plot_note;
  for (const auto& png : images) md << "![" << png << "](" << png << ")\n\n";
  md << "## Worst configurations\n\n";
  for (size_t i = 0; i < worst.size() && i < 10; ++i) {
    if (worst[i].rate >= 1) break;
    md << "- configuration " << worst[i].config << " (cell " << c.CellOf(worst[i].config) << "): " << worst[i].what
       << "\n  `" << ReplayCommand(c, dir, worst[i].config) << "`\n";
  }
  if (worst.empty() || worst.front().rate >= 1) md << "Every part of every configuration was picked.\n";
  perception::WriteFileAtomically((fs::path(dir) / "report.md").string(), md.str());
  std::printf("%s", table.str().c_str());
  std::printf("wrote %s/: summary.csv parts.csv report.md%s\n", dir.c_str(),
              images.empty() ? "" : (" and " + std::to_string(images.size()) + " plots").c_str());
  return kOk;
}

}  // namespace traytwin::apps

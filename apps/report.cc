#include "apps/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <numeric>
#include <set>
#include <sstream>
#include <vector>

#include "apps/campaign.h"
#include "apps/commands.h"
#include "apps/report_cells.h"
#include "apps/report_html.h"
#include "common/assets.h"
#include "common/json_io.h"
#include "common/output_file.h"
#include "sim/pick.h"

namespace traytwin::apps {

namespace fs = std::filesystem;

namespace {

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char ch : s) out += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return out + "\"";
}

std::string OverridesText(const std::vector<sim::SceneOverride>& overrides) {
  std::string text;
  for (const auto& o : overrides) text += (text.empty() ? "" : ", ") + o.key + " = " + o.value;
  return text;
}

// summary.csv's figures of one cell, name and value; a twin's under the same names, prefixed
std::vector<std::pair<std::string, std::string>> CsvFigures(
    const CellStats& s, const std::vector<std::string>& reasons) {
  double lo, hi;
  s.Interval(&lo, &hi);
  std::vector<std::pair<std::string, std::string>> f = {{"configs", std::to_string(s.configs)},
                                                        {"errors", std::to_string(s.errors)},
                                                        {"parts", std::to_string(s.parts)},
                                                        {"succeeded", std::to_string(s.succeeded)},
                                                        {"success_rate", Num(s.rate(), 6)},
                                                        {"ci95_lo", Num(lo, 6)},
                                                        {"ci95_hi", Num(hi, 6)}};
  for (const auto& r : reasons)
    f.push_back({r, std::to_string(s.failures.count(r) ? s.failures.at(r) : 0)});
  const double cycle_mean =
      s.cycle.empty() ? NAN : std::accumulate(s.cycle.begin(), s.cycle.end(), 0.0) / s.cycle.size();
  f.insert(f.end(), {{"grasp_error_mm_p50", Num(Percentile(s.grasp_error, 0.5))},
                     {"grasp_error_mm_p95", Num(Percentile(s.grasp_error, 0.95))},
                     {"axis_error_deg_p50", Num(Percentile(s.axis_error, 0.5))},
                     {"axis_error_deg_p95", Num(Percentile(s.axis_error, 0.95))},
                     {"cycle_time_mean_s", Num(cycle_mean)}});
  return f;
}

std::string NotPickedText(const CellStats& s) {
  if (s.parts == s.succeeded) return s.parts ? "every part picked" : "no parts";
  return std::to_string(s.parts - s.succeeded) + " of " + std::to_string(s.parts) +
         " parts not picked";
}

std::string RateText(const CellStats& s) {
  double lo, hi;
  s.Interval(&lo, &hi);
  return s.parts
             ? Num(100 * s.rate(), 4) + " % (" + Num(100 * lo, 4) + "-" + Num(100 * hi, 4) + " %)"
             : "";
}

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

// The sweep's target: per combination of the other swept keys, the smallest value of the
// target's key from which on every cell reaches the success rate.
std::string TargetMarkdown(const Campaign& c, const std::vector<int>& own,
                           const std::vector<CellStats>& cells) {
  const Campaign::Target& t = *c.target;
  auto ValueOf = [&](int cell, const std::string& key) {
    for (const auto& o : c.cells[cell].overrides) {
      if (o.key == key) return o.value;
    }
    return std::string();
  };
  std::map<std::string, std::vector<std::pair<double, int>>>
      groups;  // the others' values -> (value, cell)
  std::ostringstream md;
  const std::string rate = Num(100 * t.success, 4) + " %";
  md << "## Smallest " << t.key << " reaching " << rate << "\n\n";
  for (const int i : own) {
    std::string others;
    for (const std::string& k : c.swept_keys) {
      if (k != t.key) others += (others.empty() ? "" : ", ") + k + " = " + ValueOf(i, k);
    }
    char* end = nullptr;
    const std::string v = ValueOf(i, t.key);
    const double x = std::strtod(v.c_str(), &end);
    if (v.empty() || *end != 0) {
      md << "Cell " << i << "'s " << t.key << " (" << v
         << ") is not a number: no smallest value.\n\n";
      return md.str();
    }
    groups[others].push_back({x, i});
  }
  // of cells sorted by the key's value: the smallest from which on all reach the rate
  const CellStats none;
  auto Smallest = [&](const std::vector<std::pair<double, int>>& members, bool twins) {
    // a twin the campaign lacks counts as a cell with no records
    auto Of = [&](int m) -> const CellStats& {
      const int i = twins ? c.TwinOf(members[m].second) : members[m].second;
      return i >= 0 ? cells.at(i) : none;
    };
    int from = -1;
    for (int m = static_cast<int>(members.size()) - 1; m >= 0; --m) {
      if (!(Of(m).rate() >= t.success)) break;
      from = m;
    }
    if (from < 0) {
      return "none (" + Num(members.back().first, 6) + ": " +
             Num(100 * Of(members.size() - 1).rate(), 4) + " %)";
    }
    double lo, hi;
    Of(from).Interval(&lo, &hi);
    return Num(members[from].first, 6) + " (" + Num(100 * Of(from).rate(), 4) +
           " %, 95 % interval " + Num(100 * lo, 4) + "-" + Num(100 * hi, 4) + " %)";
  };
  const bool compare = !c.compare.empty();
  md << "The smallest value from which on every larger one picks at least " << rate
     << " of the parts, its success rate and 95 % interval"
     << (compare ? ", for the cells and for their twins" : "") << ":\n\n| other keys | " << t.key
     << " |" << (compare ? " with " + OverridesText(c.compare) + " |" : "") << "\n|---|---|"
     << (compare ? "---|" : "") << "\n";
  for (auto& [others, members] : groups) {
    std::sort(members.begin(), members.end());
    md << "| " << (others.empty() ? "-" : others) << " | " << Smallest(members, false) << " |"
       << (compare ? " " + Smallest(members, true) + " |" : "") << "\n";
  }
  md << "\n";
  return md.str();
}

int WriteReport(const std::string& dir, const ReportOptions& options) {
  const Campaign c = ReadCampaign(dir);
  CampaignRecords read = RecordsOf(c);
  for (const std::string& w : read.ReadDirectory(dir))
    std::fprintf(stderr, "traytwin: warning: %s\n", w.c_str());
  const std::map<int, nlohmann::json>& records = read.records();
  const bool compare = !c.compare.empty();
  const std::string twin_label = "with " + OverridesText(c.compare);
  // the cells of the table: the campaign's own; their twins are shown beside them
  std::vector<int> own;
  for (size_t i = 0; i < c.cells.size(); ++i) {
    if (c.cells[i].twin_of < 0) own.push_back(static_cast<int>(i));
  }
  std::vector<CellStats> cells(c.cells.size());
  std::vector<std::string> reasons;
  for (int f = 1; f < sim::kNumPickFailures; ++f)
    reasons.push_back(sim::FailureName(static_cast<sim::PickFailure>(f)));

  std::ostringstream parts_csv;
  parts_csv << "config,seed,cell" << (compare ? ",twin_of" : "");
  for (const auto& k : c.swept_keys) parts_csv << "," << k;
  parts_csv << ",row,col,tilt_deg,success,reason,grasp_error_mm,axis_error_deg,cycle_time_s,"
               "perception_status,points\n";
  std::map<int, std::pair<double, std::string>> outcome;  // config -> rate (-1: error), what
  for (const auto& [config, r] : records) {
    const int cell = r["cell"];
    cells.at(cell).Add(r, c.SeedConfigOf(config), compare);
    if (r.contains("error")) {
      outcome[config] = {-1, "error: " + r["error"].get<std::string>()};
      continue;
    }
    std::map<std::string, int> why;
    for (const auto& p : r["parts"]) {
      if (!p["success"].get<bool>()) ++why[p["reason"].get<std::string>()];
      parts_csv << config << "," << r["seed"] << "," << cell;
      if (compare)
        parts_csv << ","
                  << (c.cells[cell].twin_of < 0 ? "" : std::to_string(c.cells[cell].twin_of));
      for (const auto& k : c.swept_keys) parts_csv << "," << CsvField(r["overrides"].value(k, ""));
      auto Opt = [&p](const char* key) {
        return p[key].is_null() ? "" : Num(p[key].get<double>(), 5);
      };
      parts_csv << "," << p["hole"][0] << "," << p["hole"][1] << ","
                << Num(p["tilt_deg"].get<double>(), 5) << "," << (p["success"].get<bool>() ? 1 : 0)
                << "," << p["reason"].get<std::string>() << "," << Opt("grasp_error_mm") << ","
                << Opt("axis_error_deg") << "," << Opt("cycle_time_s") << ","
                << CsvField(p.value("perception_status", "")) << ","
                << (p.contains("points") ? std::to_string(p["points"].get<int>()) : "") << "\n";
    }
    std::string what = Num(100 * r["summary"]["success_rate"].get<double>(), 4) + " %";
    for (const auto& [reason, n] : why) what += ", " + reason + " " + std::to_string(n);
    outcome[config] = {r["summary"]["success_rate"], what};
  }
  std::set<std::string> fact_keys;
  for (const CellStats& s : cells) {
    for (const auto& [key, fact] : s.facts) fact_keys.insert(key);
  }

  std::ostringstream summary;
  summary << "cell";
  for (const auto& k : c.swept_keys) summary << "," << k;
  for (const auto& [name, value] : CsvFigures(CellStats(), reasons)) summary << "," << name;
  if (compare) {
    summary << ",compare_cell";
    for (const auto& [name, value] : CsvFigures(CellStats(), reasons))
      summary << ",compare_" << name;
    summary << ",compare_difference_points,picked_by_twin_only,picked_by_cell_only";
  }
  for (const auto& k : fact_keys)
    summary << ",perception_" << k << (compare ? ",compare_perception_" + k : "");
  summary << "\n";
  std::ostringstream table;
  table << "| cell |";
  for (const auto& k : c.swept_keys) table << " " << k << " |";
  table << " configs | success | 95 % interval |"
        << (compare ? " " + twin_label + " | twin - cell (points) |" : "")
        << " failures | grasp error p50 / p95 mm | axis p50 / p95 deg |\n|---|";
  for (size_t k = 0; k < c.swept_keys.size() + (compare ? 2 : 0); ++k) table << "---|";
  table << "---|---|---|---|---|---|\n";
  std::ostringstream why;
  for (const int i : own) {
    const CellStats& s = cells[i];
    const int twin = c.TwinOf(i);
    double lo, hi;
    s.Interval(&lo, &hi);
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
    for (const auto& [name, value] : CsvFigures(s, reasons)) summary << "," << value;
    const std::string label =
        "cell " + std::to_string(i) +
        (c.cells[i].overrides.empty() ? "" : " (" + OverridesText(c.cells[i].overrides) + ")");
    why << "**" << label << "**: " << NotPickedText(s) << "\n\n"
        << WhyMarkdown(s) << (s.parts > s.succeeded ? "\n" : "");
    std::string twin_rate, difference;
    if (twin >= 0) {
      const CellStats& t = cells[twin];
      const double diff = 100 * (t.rate() - s.rate());
      twin_rate = RateText(t);
      difference = std::isfinite(diff) ? (diff > 0 ? "+" : "") + Num(diff, 3) : "";
      summary << "," << twin;
      for (const auto& [name, value] : CsvFigures(t, reasons)) summary << "," << value;
      summary << "," << Num(diff, 6) << "," << PickedOnlyBy(t, s) << "," << PickedOnlyBy(s, t);
      why << "*" << twin_label << "* (cell " << twin << "): " << NotPickedText(t)
          << "; on the same trays it picked " << PickedOnlyBy(t, s)
          << " part(s) the cell did not, and missed " << PickedOnlyBy(s, t)
          << " the cell picked\n\n"
          << WhyMarkdown(t) << (t.parts > t.succeeded ? "\n" : "");
    }
    for (const auto& k : fact_keys) {
      summary << "," << CsvField(s.facts.count(k) ? FactText(s.facts.at(k)) : "");
      if (twin >= 0)
        summary << ","
                << CsvField(cells[twin].facts.count(k) ? FactText(cells[twin].facts.at(k)) : "");
    }
    summary << "\n";
    table << " " << s.configs << (s.errors ? " (" + std::to_string(s.errors) + " errors)" : "")
          << " | " << Num(100 * s.rate(), 4) << " % | " << Num(100 * lo, 4) << "-"
          << Num(100 * hi, 4) << " % |"
          << (compare ? " " + twin_rate + " | " + difference + " |" : "") << " " << FailuresText(s)
          << " | " << Num(Percentile(s.grasp_error, 0.5), 3) << " / "
          << Num(Percentile(s.grasp_error, 0.95), 3) << " | "
          << Num(Percentile(s.axis_error, 0.5), 3) << " / "
          << Num(Percentile(s.axis_error, 0.95), 3) << " |\n";
  }
  WriteOutputFile((fs::path(dir) / "summary.csv").string(), summary.str());
  WriteOutputFile((fs::path(dir) / "parts.csv").string(), parts_csv.str());

  std::string plot_note;
  std::vector<std::string> images;
  if (options.plots) {
    const std::string script = ScriptsDir() + "/plot_report.py";
    // Debian's interpreter, the one python3-matplotlib is installed for
    const std::string python = fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
    const std::string cmd = python + " '" + script + "' '" + dir + "'";
    const int rc = std::system(cmd.c_str());
    if (rc != 0)
      plot_note =
          "The plots were not drawn (`" + cmd + "` failed; it needs python3-matplotlib).\n\n";
    for (const char* png : {"success_by_cell.png", "success_vs_target.png", "success_vs_tilt.png",
                            "errors.png", "heatmap.png"}) {
      if (fs::exists(fs::path(dir) / png)) images.push_back(png);
    }
  }
  // the worst of the campaign's own configurations, each with its twin's outcome
  std::vector<int> worst;
  for (const auto& [config, o] : outcome) {
    if (c.cells[c.CellOf(config)].twin_of < 0) worst.push_back(config);
  }
  std::sort(worst.begin(), worst.end(), [&outcome](int a, int b) {
    return outcome[a].first != outcome[b].first ? outcome[a].first < outcome[b].first : a < b;
  });
  std::ostringstream md;
  md << "# traytwin " << CampaignKindName(c.kind) << ": " << c.source << "\n\n"
     << records.size() << " of " << c.size() << " configurations (" << own.size() << " cell(s) x "
     << c.configs_per_cell
     << (compare ? ", each cell also " + twin_label + " on the same trays" : "") << "), "
     << sim::ScorerName(c.scorer) << " scorer, base seed " << c.base_seed << ".\n\n"
     << table.str() << "\nPer cell: `summary.csv`; per part: `parts.csv`.\n\n"
     << plot_note;
  for (const auto& png : images) md << "![" << png << "](" << png << ")\n\n";
  if (c.target) md << TargetMarkdown(c, own, cells);
  md << "## Why parts were not picked\n\n" << why.str();
  if (!fact_keys.empty()) {
    md << "## Perception per cell\n\nWhat the records give in `summary.perception.cell`: per cell, "
          "the mean over its configurations of each number, the most common value of anything "
          "else.\n\n| cell |";
    for (const auto& k : fact_keys) md << " " << k << " |";
    md << "\n|---|";
    for (size_t k = 0; k < fact_keys.size(); ++k) md << "---|";
    md << "\n";
    for (const int i : own) {
      for (const int cell : {i, c.TwinOf(i)}) {
        if (cell < 0) continue;
        md << "| " << i << (cell == i ? "" : " " + twin_label) << " |";
        for (const auto& k : fact_keys)
          md << " " << (cells[cell].facts.count(k) ? FactText(cells[cell].facts.at(k)) : "")
             << " |";
        md << "\n";
      }
    }
    md << "\n";
  }
  md << "## Worst configurations\n\n";
  for (size_t i = 0; i < worst.size() && i < 10; ++i) {
    const int config = worst[i];
    if (outcome[config].first >= 1) break;
    const int twin = c.TwinOf(c.CellOf(config));
    const int twin_config = twin * c.configs_per_cell + config % c.configs_per_cell;
    md << "- configuration " << config << " (cell " << c.CellOf(config)
       << "): " << outcome[config].second;
    if (twin >= 0 && outcome.count(twin_config)) {
      md << "; " << twin_label << " (configuration " << twin_config
         << "): " << outcome[twin_config].second;
    }
    md << "\n  `" << ReplayCommand(c, dir, config) << "`\n";
  }
  if (worst.empty() || outcome[worst.front()].first >= 1)
    md << "Every part of every configuration was picked.\n";
  WriteOutputFile((fs::path(dir) / "report.md").string(), md.str());
  HtmlReportInput html{&c, &records, &cells, own, images, {}, dir};
  html.gallery = MakeGallery(c, dir, records, options.gallery);
  WriteOutputFile((fs::path(dir) / "report.html").string(), HtmlReportText(html));
  std::printf("%s", table.str().c_str());
  std::printf("wrote %s/: summary.csv parts.csv report.md report.html%s\n", dir.c_str(),
              images.empty() ? "" : (" and " + std::to_string(images.size()) + " plots").c_str());
  return kOk;
}

}  // namespace traytwin::apps

#include "apps/report_html.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <set>
#include <sstream>
#include <utility>

#include "apps/report.h"
#include "perception/tray_prior.h"
#include "sim/pick.h"

namespace traytwin::apps {

namespace {

std::string Escape(const std::string& s) {
  std::string out;
  for (const char ch : s) {
    switch (ch) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += ch;
    }
  }
  return out;
}

// a relative path as an attribute value: each segment's reserved characters percent-encoded
std::string UrlOf(const std::string& path) {
  static const char* kHex = "0123456789ABCDEF";
  std::string out;
  for (const unsigned char ch : path) {
    if (std::isalnum(ch) || std::string("/._-~").find(static_cast<char>(ch)) != std::string::npos) {
      out += static_cast<char>(ch);
    } else {
      out += '%';
      out += kHex[ch >> 4];
      out += kHex[ch & 15];
    }
  }
  return out;
}

const char* kStyle = R"(
body{font:14px/1.4 system-ui,sans-serif;margin:1.5em auto;max-width:1200px;padding:0 1em;color:#222}
h1{font-size:1.5em}h2{margin-top:1.6em;border-bottom:1px solid #ccc}
table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}
th{background:#f2f2f2}td.l,th.l{text-align:left}
table.heat td{width:3.2em;height:2.6em;text-align:center;font-size:11px;line-height:1.2}
table.heat th{font-weight:normal;font-size:11px}
.heats{display:flex;flex-wrap:wrap;gap:1.5em;align-items:flex-start}.heats figure{margin:0}
.heats figcaption{max-width:16em}td{white-space:nowrap}
figcaption{font-size:12px;color:#555;max-width:40em}
.plots img{max-width:100%;height:auto;margin:.5em 0;display:block}
.gallery{display:grid;grid-template-columns:repeat(auto-fill,minmax(340px,1fr));gap:1em}
.card{border:1px solid #ccc;border-radius:4px;padding:.5em}
.card img,.card video{width:160px;height:auto;vertical-align:top;background:#eee}
a.play{display:flex;align-items:center;justify-content:center;width:160px;height:120px;
background:#333;color:#fff;text-decoration:none;border-radius:3px}
.card .media{display:flex;gap:6px;flex-wrap:wrap}
.card code{display:block;font-size:11px;word-break:break-all;background:#f6f6f6;padding:3px}
.note{color:#a50;font-size:12px}.reason{font-weight:bold}
svg text{font-size:11px}
)";

// a pick's video element is made when its link is followed: a page of many videos opens as
// fast as one of none (each element costs the browser a media player, even unloaded)
const char* kScript = R"(
document.querySelectorAll('a.play').forEach(function (a) {
  a.addEventListener('click', function (event) {
    event.preventDefault();
    var v = document.createElement('video');
    v.src = a.dataset.video;
    v.controls = true;
    v.muted = true;
    v.preload = 'metadata';
    a.replaceWith(v);
    v.play().catch(function () {});
  });
});
document.querySelectorAll('button.copy').forEach(function (b) {
  b.addEventListener('click', function () {
    var text = b.previousElementSibling.textContent;
    var done = function () { b.textContent = 'copied'; };
    var select = function () {
      var r = document.createRange();
      r.selectNodeContents(b.previousElementSibling);
      var s = window.getSelection();
      s.removeAllRanges();
      s.addRange(r);
      b.textContent = 'selected: Ctrl+C';
    };
    if (navigator.clipboard) navigator.clipboard.writeText(text).then(done, select);
    else select();
  });
});
)";

std::string Percent(double rate) { return Num(100 * rate, 4) + " %"; }

std::string IntervalText(long succeeded, long parts) {
  double lo, hi;
  WilsonInterval(succeeded, parts, &lo, &hi);
  return Num(100 * lo, 4) + "-" + Num(100 * hi, 4) + " %";
}

std::string ValueOf(const CampaignCell& cell, const std::string& key) {
  for (const auto& o : cell.overrides) {
    if (o.key == key) return o.value;
  }
  return "";
}

// the success rate's colour: red at 80 % and below, through yellow to green at 100 %
std::string HeatColour(double rate) {
  const double t = std::clamp((rate - 0.8) / 0.2, 0.0, 1.0);
  return "hsl(" + Num(120 * t, 3) + ",70%," + Num(55 + 20 * t, 3) + "%)";
}

struct HoleCount {
  long parts = 0, succeeded = 0;
};

// parts and successes by hole over the configurations of `cells`
std::map<std::pair<int, int>, HoleCount> HoleCounts(const HtmlReportInput& in,
                                                    const std::set<int>& cells) {
  std::map<std::pair<int, int>, HoleCount> holes;
  for (const auto& [config, r] : *in.records) {
    if (r.contains("error") || !cells.count(r["cell"].get<int>())) continue;
    for (const auto& p : r["parts"]) {
      HoleCount& h = holes[{p["hole"][0].get<int>(), p["hole"][1].get<int>()}];
      ++h.parts;
      h.succeeded += p["success"].get<bool>() ? 1 : 0;
    }
  }
  return holes;
}

std::string HeatMap(const std::map<std::pair<int, int>, HoleCount>& holes,
                    const std::string& caption) {
  // a tray has at most perception::kMaxTraySide rows and columns; a record's hole beyond
  // them is counted, not drawn
  int rows = 0, cols = 0;
  long beyond = 0;
  for (const auto& [hole, h] : holes) {
    if (hole.first >= perception::kMaxTraySide || hole.second >= perception::kMaxTraySide) {
      ++beyond;
      continue;
    }
    rows = std::max(rows, hole.first + 1);
    cols = std::max(cols, hole.second + 1);
  }
  std::ostringstream html;
  html << "<figure><table class=\"heat\"><tr><th></th>";
  for (int c = 0; c < cols; ++c) html << "<th>" << c << "</th>";
  html << "</tr>";
  for (int r = 0; r < rows; ++r) {
    html << "<tr><th>" << r << "</th>";
    for (int c = 0; c < cols; ++c) {
      const auto it = holes.find({r, c});
      if (it == holes.end() || it->second.parts == 0) {
        html << "<td style=\"background:#eee\" title=\"[" << r << ", " << c
             << "]: no parts\"></td>";
        continue;
      }
      const HoleCount& h = it->second;
      const double rate = static_cast<double>(h.succeeded) / h.parts;
      html << "<td style=\"background:" << HeatColour(rate) << "\" title=\"[" << r << ", " << c
           << "]: " << h.succeeded << " of " << h.parts << " picked, 95 % interval "
           << IntervalText(h.succeeded, h.parts) << "\">" << Num(100 * rate, 3) << "<br>n "
           << h.parts << "</td>";
    }
    html << "</tr>";
  }
  html << "</table><figcaption>" << Escape(caption)
       << (beyond ? "; " + std::to_string(beyond) + " hole(s) beyond the largest tray left out"
                  : "")
       << "</figcaption></figure>";
  return html.str();
}

std::string HeatMaps(const HtmlReportInput& in) {
  const Campaign& c = *in.campaign;
  std::ostringstream html;
  html << "<h2>Success by hole</h2><p>Per hole [row, column] of the tray: the percentage of its "
          "parts picked and the number of parts it held (n) over the configurations; red at 80 "
          "% and below, green at 100 %; the tooltip gives the 95 % interval.</p>"
          "<div class=\"heats\">";
  const std::set<int> own(in.own.begin(), in.own.end());
  html << HeatMap(HoleCounts(in, own),
                  "every configuration" + std::string(c.compare.empty() ? "" : " (the cells')"));
  std::set<int> twins;
  for (const int i : in.own) {
    if (c.TwinOf(i) >= 0) twins.insert(c.TwinOf(i));
  }
  if (!twins.empty()) {
    std::string label;
    for (const auto& o : c.compare) label += (label.empty() ? "" : ", ") + o.key + " = " + o.value;
    html << HeatMap(HoleCounts(in, twins), "the twins, with " + label);
  }
  // one map per cell for a sweep, as many as stay readable
  constexpr size_t kMaxCellMaps = 36;
  if (c.kind == CampaignKind::kSweep && in.own.size() > 1) {
    for (size_t k = 0; k < in.own.size() && k < kMaxCellMaps; ++k) {
      std::string label = "cell " + std::to_string(in.own[k]);
      for (const auto& o : c.cells[in.own[k]].overrides) label += ", " + o.key + " = " + o.value;
      html << HeatMap(HoleCounts(in, {in.own[k]}), label);
    }
  }
  html << "</div>";
  if (c.kind == CampaignKind::kSweep && in.own.size() > kMaxCellMaps)
    html << "<p>The maps of " << in.own.size() - kMaxCellMaps
         << " more cells are left out; parts.csv has every part.</p>";
  return html.str();
}

std::string SummaryHtml(const HtmlReportInput& in) {
  const Campaign& c = *in.campaign;
  const std::vector<CellStats>& cells = *in.cells;
  long parts = 0, succeeded = 0;
  int configs = 0, errors = 0;
  for (const int i : in.own) {
    parts += cells[i].parts;
    succeeded += cells[i].succeeded;
    configs += cells[i].configs;
    errors += cells[i].errors;
  }
  std::ostringstream html;
  html << "<h2>Summary</h2><p><b>" << succeeded << " of " << parts << " parts picked";
  if (parts) html << ": " << Percent(static_cast<double>(succeeded) / parts);
  html << "</b>" << (parts ? " (95 % Wilson interval " + IntervalText(succeeded, parts) + ")" : "")
       << " in " << configs << " configurations"
       << (errors ? ", " + std::to_string(errors) + " of them errors" : "")
       << (c.compare.empty() ? "" : ", the cells' own") << ".</p>";
  html << "<table><tr><th>cell</th>";
  for (const auto& k : c.swept_keys) html << "<th class=\"l\">" << Escape(k) << "</th>";
  html << "<th>configs</th><th>parts</th><th>success</th><th>95 % interval</th>";
  if (!c.compare.empty()) html << "<th>twin's success</th><th>twin's 95 % interval</th>";
  html << "<th class=\"l\">failures</th></tr>";
  for (const int i : in.own) {
    const CellStats& s = cells[i];
    html << "<tr><td>" << i << "</td>";
    for (const auto& k : c.swept_keys)
      html << "<td class=\"l\">" << Escape(ValueOf(c.cells[i], k)) << "</td>";
    html << "<td>" << s.configs << (s.errors ? " (" + std::to_string(s.errors) + " errors)" : "")
         << "</td><td>" << s.parts << "</td><td>" << (s.parts ? Percent(s.rate()) : "")
         << "</td><td>" << (s.parts ? IntervalText(s.succeeded, s.parts) : "") << "</td>";
    if (!c.compare.empty()) {
      const int t = c.TwinOf(i);
      const bool has = t >= 0 && cells[t].parts;
      html << "<td>" << (has ? Percent(cells[t].rate()) : "") << "</td><td>"
           << (has ? IntervalText(cells[t].succeeded, cells[t].parts) : "") << "</td>";
    }
    html << "<td class=\"l\">" << Escape(FailuresText(s)) << "</td></tr>";
  }
  html << "</table>";
  return html.str();
}

struct KeyPoint {
  std::string value;
  long parts = 0, succeeded = 0, twin_parts = 0, twin_succeeded = 0;
};

// the own cells' parts by the value of `key` (the other keys' cells together), in the order
// of the values' first appearance, or by number when every value is one
std::vector<KeyPoint> PointsOf(const HtmlReportInput& in, const std::string& key, bool* numeric) {
  const Campaign& c = *in.campaign;
  std::vector<KeyPoint> points;
  for (const int i : in.own) {
    const std::string v = ValueOf(c.cells[i], key);
    auto it =
        std::find_if(points.begin(), points.end(), [&](const KeyPoint& p) { return p.value == v; });
    if (it == points.end()) it = points.insert(points.end(), KeyPoint{v});
    it->parts += (*in.cells)[i].parts;
    it->succeeded += (*in.cells)[i].succeeded;
    if (c.TwinOf(i) >= 0) {
      it->twin_parts += (*in.cells)[c.TwinOf(i)].parts;
      it->twin_succeeded += (*in.cells)[c.TwinOf(i)].succeeded;
    }
  }
  *numeric = !points.empty();
  for (const KeyPoint& p : points) {
    char* end = nullptr;
    std::strtod(p.value.c_str(), &end);
    *numeric = *numeric && !p.value.empty() && *end == 0;
  }
  if (*numeric)
    std::sort(points.begin(), points.end(), [](const KeyPoint& a, const KeyPoint& b) {
      return std::atof(a.value.c_str()) < std::atof(b.value.c_str());
    });
  return points;
}

// x of each point: by value when every value is a number, evenly spaced otherwise
std::vector<double> Positions(const std::vector<KeyPoint>& points, bool numeric) {
  std::vector<double> x(points.size(), 0.5);
  if (points.size() < 2) return x;
  const double first = std::atof(points.front().value.c_str());
  const double last = std::atof(points.back().value.c_str());
  for (size_t k = 0; k < points.size(); ++k) {
    x[k] = numeric && last > first ? (std::atof(points[k].value.c_str()) - first) / (last - first)
                                   : static_cast<double>(k) / (points.size() - 1);
  }
  return x;
}

// the success rate against the value of `key`, each point with its interval as a bar
std::string KeyPlotSvg(const HtmlReportInput& in, const std::string& key) {
  bool numeric = false;
  const std::vector<KeyPoint> points = PointsOf(in, key, &numeric);
  const std::vector<double> x = Positions(points, numeric);
  // the rate axis from a tenth below the lowest interval to 100 %
  double low = 1;
  for (const KeyPoint& p : points) {
    double lo = 1, hi = 1;
    if (p.parts) WilsonInterval(p.succeeded, p.parts, &lo, &hi);
    low = std::min(low, lo);
    if (p.twin_parts) WilsonInterval(p.twin_succeeded, p.twin_parts, &lo, &hi);
    low = std::min(low, lo);
  }
  low = std::max(0.0, std::floor(low * 10 - 1e-9) / 10);
  if (low > 0.9) low = 0.9;
  const double w = 520, h = 240, left = 56, right = 16, top = 12, bottom = 40;
  auto X = [&](double t) { return left + t * (w - left - right); };
  auto Y = [&](double rate) { return top + (1 - (rate - low) / (1 - low)) * (h - top - bottom); };
  std::ostringstream svg;
  svg << "<figure><svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << w << "\" height=\"" << h
      << "\" viewBox=\"0 0 " << w << " " << h << "\" role=\"img\"><rect x=\"" << left << "\" y=\""
      << top << "\" width=\"" << w - left - right << "\" height=\"" << h - top - bottom
      << "\" fill=\"none\" stroke=\"#999\"/>";
  for (int k = 0; k <= 4; ++k) {
    const double rate = low + k * (1 - low) / 4;
    svg << "<line x1=\"" << left << "\" x2=\"" << w - right << "\" y1=\"" << Y(rate) << "\" y2=\""
        << Y(rate) << "\" stroke=\"#eee\"/><text x=\"" << left - 4 << "\" y=\"" << Y(rate) + 4
        << "\" text-anchor=\"end\">" << Num(100 * rate, 3) << " %</text>";
  }
  for (size_t k = 0; k < points.size(); ++k)
    svg << "<text x=\"" << X(x[k]) << "\" y=\"" << h - bottom + 16 << "\" text-anchor=\"middle\">"
        << Escape(points[k].value) << "</text>";
  svg << "<text x=\"" << X(0.5) << "\" y=\"" << h - 6 << "\" text-anchor=\"middle\">" << Escape(key)
      << "</text>";
  for (const bool twin : {false, true}) {
    std::string line;
    for (size_t k = 0; k < points.size(); ++k) {
      const long n = twin ? points[k].twin_parts : points[k].parts;
      const long ok = twin ? points[k].twin_succeeded : points[k].succeeded;
      if (n == 0) continue;
      double lo, hi;
      WilsonInterval(ok, n, &lo, &hi);
      const double rate = static_cast<double>(ok) / n;
      const std::string colour = twin ? "#d62" : "#26a";
      line += (line.empty() ? "" : " ") + Num(X(x[k]), 6) + "," + Num(Y(rate), 6);
      svg << "<line x1=\"" << X(x[k]) << "\" x2=\"" << X(x[k]) << "\" y1=\"" << Y(lo) << "\" y2=\""
          << Y(hi) << "\" stroke=\"" << colour << "\"/><circle cx=\"" << X(x[k]) << "\" cy=\""
          << Y(rate) << "\" r=\"3.5\" fill=\"" << colour << "\"><title>"
          << Escape(key + " = " + points[k].value) << (twin ? " (twins)" : "") << ": " << ok
          << " of " << n << " picked, " << Percent(rate) << ", 95 % interval "
          << IntervalText(ok, n) << "</title></circle>";
    }
    if (!line.empty())
      svg << "<polyline points=\"" << line << "\" fill=\"none\" stroke=\""
          << (twin ? "#d62\" stroke-dasharray=\"5,4" : "#26a") << "\"/>";
  }
  svg << "</svg><figcaption>success rate against " << Escape(key) << "</figcaption></figure>";
  return svg.str();
}

}  // namespace

std::string HtmlReportText(const HtmlReportInput& in) {
  const Campaign& c = *in.campaign;
  const std::string title = std::string("traytwin ") + CampaignKindName(c.kind) + ": " + c.source;
  std::ostringstream html;
  html << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><meta "
          "name=\"viewport\" content=\"width=device-width,initial-scale=1\"><title>"
       << Escape(title) << "</title><style>" << kStyle << "</style></head><body>\n<h1>"
       << Escape(title) << "</h1><p>" << in.records->size() << " of " << c.size()
       << " configurations recorded (" << in.own.size() << " cell(s) x " << c.configs_per_cell
       << (c.compare.empty() ? "" : ", each cell beside its twin on the same trays") << "), "
       << sim::ScorerName(c.scorer) << " scorer, base seed " << c.base_seed
       << ". The same figures: <a href=\"report.md\">report.md</a>, <a "
          "href=\"summary.csv\">summary.csv</a>, <a href=\"parts.csv\">parts.csv</a>.</p>\n";
  html << SummaryHtml(in) << "\n" << HeatMaps(in) << "\n";
  if (c.kind == CampaignKind::kSweep && !c.swept_keys.empty()) {
    html << "<h2>Success against each swept key</h2><p>The share of parts picked, with its 95 % "
            "Wilson interval, over the cells of each value (the other keys' cells together)"
         << (c.compare.empty() ? "" : "; the twins dashed") << ".</p>";
    for (const auto& key : c.swept_keys) html << KeyPlotSvg(in, key);
  }
  if (!in.plots.empty()) {
    html << "<h2>Plots</h2><div class=\"plots\">";
    for (const auto& png : in.plots)
      html << "<img src=\"" << UrlOf(png) << "\" alt=\"" << Escape(png)
           << "\" loading=\"lazy\" decoding=\"async\">";
    html << "</div>\n";
  }
  html << "<h2>Failures</h2>";
  const Gallery& g = in.gallery;
  if (g.shown.empty()) html << "<p>Every part of every configuration was picked.</p>";
  if (!g.shown.empty())
    html << "<p>Each part not picked, the worst configurations first: the camera frame around "
            "its hole (the part ringed), why, the video of its pick, and the command that runs "
            "the configuration again. "
         << (g.rerun_configs ? "The media are of the " + std::to_string(g.rerun_configs) +
                                   " worst configuration(s), run again for them; "
                             : std::string("No configuration was run again for media; "))
         << "<code>traytwin report " << Escape(in.dir)
         << " --gallery N</code> runs the N worst again.</p>";
  html << "<div class=\"gallery\">";
  for (const GalleryEntry& e : g.shown) {
    html << "<div class=\"card\"><div>configuration " << e.config << ", cell " << e.cell
         << ", hole [" << e.hole[0] << ", " << e.hole[1] << "]: <span class=\"reason\">"
         << Escape(e.reason) << "</span></div><div class=\"media\">";
    if (!e.crop.empty())
      html << "<img src=\"" << UrlOf(e.crop) << "\" alt=\"frame around hole [" << e.hole[0] << ", "
           << e.hole[1] << "]\" loading=\"lazy\" decoding=\"async\">";
    if (!e.video.empty())
      html << "<a class=\"play\" href=\"" << UrlOf(e.video) << "\" data-video=\"" << UrlOf(e.video)
           << "\">&#9654; the pick</a>";
    html << "</div><div>" << Escape(e.detail) << "</div>";
    if (!e.note.empty()) html << "<div class=\"note\">" << Escape(e.note) << "</div>";
    html << "<code>" << Escape(e.replay) << "</code><button class=\"copy\">copy</button></div>\n";
  }
  html << "</div>";
  if (g.rest > 0)
    html << "<p>" << g.rest
         << " more failed part(s) are not shown; parts.csv lists every part.</p>";
  html << "<script>" << kScript << "</script></body></html>\n";
  return html.str();
}

}  // namespace traytwin::apps

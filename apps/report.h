#pragma once
/// The report of a campaign directory: `summary.csv` (one row per cell: success rate with its
/// 95 % Wilson interval, failures by reason, perception error percentiles, mean cycle time; for
/// a sweep with a comparison the same figures of the cell's twin beside them, `compare_*`),
/// `parts.csv` (one row per part of every configuration, twins included, for plotting),
/// `report.md` (the table, why each cell's parts were not picked, the worst configurations),
/// and the plots that scripts/plot_report.py draws with matplotlib: success per cell, success
/// rate against tilt, error histograms, and a heat map over two swept keys; and `report.html`,
/// the same for a browser with a gallery of the failed parts (report_html.h).

#include <string>

#include "apps/report_gallery.h"

namespace traytwin::apps {

/// The Wilson score interval of `successes` in `n` trials at 95 %.
void WilsonInterval(long successes, long n, double* lo, double* hi);

struct ReportOptions {
  /// Run the plotting script (a missing python3-matplotlib is reported, not fatal).
  bool plots = true;
  /// report.html's gallery of failures: how many configurations are run again for its media.
  GalleryOptions gallery;
};

/// Writes the report of `dir` (its campaign.json and every results*.jsonl): the CSV files,
/// report.md, report.html (report_html.h) and, with `options.plots`, the plots. Returns an exit
/// status.
int WriteReport(const std::string& dir, const ReportOptions& options);

}  // namespace traytwin::apps

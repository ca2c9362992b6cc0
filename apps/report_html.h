#pragma once
/// `report.html`, a campaign's report for a browser: the summary (every cell's success rate with
/// its 95 % Wilson interval, and the whole campaign's), a heat map of the success rate by hole
/// (the tray's rows x columns, with the parts each hole held), the success rate against each
/// swept key (inline SVG, the twins dashed), the matplotlib plots, and a gallery of failed
/// parts (frame crop, reason, pick video, replay command). One file with its style and
/// script inside; the plots, crops and videos it shows are files beside it, linked by
/// relative paths, loaded lazily (`loading="lazy"`, `preload="none"`).

#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "apps/campaign.h"
#include "apps/report_cells.h"
#include "apps/report_gallery.h"

namespace traytwin::apps {

struct HtmlReportInput {
  const Campaign* campaign = nullptr;
  const std::map<int, nlohmann::json>* records = nullptr;
  const std::vector<CellStats>* cells = nullptr;  ///< every cell's, twins included
  std::vector<int> own;                           ///< the campaign's own cells
  std::vector<std::string> plots;                 ///< PNG files beside the page
  Gallery gallery;
  std::string dir;  ///< the campaign directory, for the command that makes more media
};

/// The text of report.html.
std::string HtmlReportText(const HtmlReportInput& in);

}  // namespace traytwin::apps

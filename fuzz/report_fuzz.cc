// The report of a campaign (traytwin report, without plots or re-runs: the CSV files, report.md
// and report.html) over any results file. The campaign is fuzz/report_campaign.json: the sweep
// the seeds come from (2 cells of 2 configurations, each with a twin), its cells' scenes
// written short; its results.jsonl is the input.

#include <cstdint>
#include <cstdio>
#include <filesystem>

#include "apps/report.h"
#include "fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace fs = std::filesystem;
  static const bool ready = [] {
    fs::copy_file(TRAYTWIN_SOURCE_DIR "/fuzz/report_campaign.json",
                  traytwin::fuzz::ScratchDir() + "/campaign.json");
    // the report says what it wrote on stdout, once an input
    return std::freopen("/dev/null", "w", stdout) != nullptr;
  }();
  TT_DEMAND(ready);
  // no plots, and no configuration run again for report.html's media
  traytwin::apps::ReportOptions options;
  options.plots = false;
  options.gallery.rerun = 0;
  traytwin::fuzz::ReadAsFile(data, size, "results.jsonl", [&options](const std::string& path) {
    traytwin::apps::WriteReport(fs::path(path).parent_path().string(), options);
  });
  return 0;
}

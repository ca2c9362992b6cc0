// The report of a campaign whose results file holds records it cannot use: refused, naming the
// file, the line and the key, as any bad input is.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/apps/cli_helpers.h"

namespace traytwin {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;
namespace cli = cli_test;

const fs::path kSeeds = fs::path(TRAYTWIN_SOURCE_DIR) / "fuzz";

// A campaign directory: the sweep of the fuzz seeds (4 cells of 2 configurations), its first
// record as it was written, then `second` as line 2.
fs::path Campaign(const std::string& name, const std::string& second) {
  const fs::path dir = cli::Scratch("report_" + name);
  fs::copy_file(kSeeds / "report_campaign.json", dir / "campaign.json");
  const std::string first = cli::Slurp(kSeeds / "corpus/report/sweep_twins.jsonl");
  std::ofstream(dir / "results.jsonl") << first.substr(0, first.find('\n') + 1) << second << "\n";
  return dir;
}

TEST(ReportInput, RecordWithAKeyOfTheWrongTypeNamesFileLineAndKey) {
  const fs::path dir = Campaign("hole", R"({"config":1,"cell":0,"seed":5,"overrides":{},)"
                                        R"("summary":{"parts":1,"succeeded":0,"success_rate":0,"failures":{}},)"
                                        R"("parts":[{"hole":"A1","success":false,"reason":"no_grasp","tilt_deg":0,)"
                                        R"("grasp_error_mm":null,"axis_error_deg":null,"cycle_time_s":null}]})");
  const cli::CliRun r = cli::Traytwin("report " + dir.string() + " --no-plots", dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr((dir / "results.jsonl").string() + ":2: parts[0].hole: expected [row, col]"));
  EXPECT_FALSE(fs::exists(dir / "report.md"));
}

TEST(ReportInput, RecordWithoutItsSummaryIsRefused) {
  const fs::path dir = Campaign("summary", R"({"config":1,"cell":0,"seed":5,"overrides":{},"parts":[]})");
  const cli::CliRun r = cli::Traytwin("report " + dir.string() + " --no-plots", dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr(":2: summary: expected an object"));
}

TEST(ReportInput, RecordOfAConfigurationTheCampaignDoesNotHaveIsRefused) {
  const fs::path dir = Campaign("config", R"({"config":9,"cell":4,"seed":5,"overrides":{},"error":"worker died"})");
  const cli::CliRun r = cli::Traytwin("report " + dir.string() + " --no-plots", dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("configuration 9 of cell 4 is none of this campaign's: it has configurations 0 to 7, 2 a cell"));
}

}  // namespace
}  // namespace traytwin

// A campaign's results file (results.jsonl), read with repair as a resumed campaign reads it:
// the records returned each hold an integer `config`, no two the same, and reading the repaired
// file again gives the same records (repair cuts only what was not a record).

#include <cstdint>
#include <set>

#include "apps/campaign.h"
#include "fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using traytwin::apps::ReadResults;
  traytwin::fuzz::ReadAsFile(data, size, "results.jsonl", [](const std::string& path) {
    std::string warning;
    const std::vector<nlohmann::json> records = ReadResults(path, true, &warning);
    std::set<int> configs;
    for (const nlohmann::json& r : records) {
      TT_DEMAND(r.is_object() && r.contains("config") && r["config"].is_number_integer());
      TT_DEMAND(configs.insert(r["config"].get<int>()).second);
    }
    TT_DEMAND(ReadResults(path, false) == records);
  });
  return 0;
}

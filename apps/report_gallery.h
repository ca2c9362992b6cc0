#pragma once
/// The gallery of failures in a campaign's report.html: the parts the records say were not
/// picked, worst configurations first. The records keep no frames or videos, so the first few
/// configurations with failures can be run again (each is seeded: the run is the recorded one)
/// to save, for each of their failed parts, the crop of the camera frame around its hole and,
/// where the campaign's scorer is the physics one, the video of its pick.

#include <array>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "apps/campaign.h"
#include "sim/gl_context.h"

namespace traytwin::apps {

/// A failed part as the gallery shows it.
struct GalleryEntry {
  int config = -1, cell = -1;
  std::array<int, 2> hole{};  ///< [row, col]
  std::string reason;         ///< the record's failure name (`jaw_on_part`)
  std::string detail;         ///< the record's detail and, for `no_grasp`, perception's reason
  /// Paths relative to the campaign directory; empty when there is none.
  std::string crop, video;
  /// What the run made again says where it differs from the record, or why a medium is
  /// missing; empty when there is nothing to say.
  std::string note;
  std::string replay;  ///< the `traytwin run` command of the configuration
};

struct GalleryOptions {
  /// Configurations with failures, worst first, run again for their crops and videos; 0: none
  /// (the gallery lists the failures without media). At most kMaxGalleryRerun.
  int rerun = 3;
  /// Failed parts shown; those beyond are counted. At least 1.
  int max_shown = 60;
  sim::GlBackend gl = sim::GlBackend::kAuto;
};

inline constexpr int kMaxGalleryRerun = 1000;

struct Gallery {
  std::vector<GalleryEntry> shown;
  long rest = 0;          ///< failed parts not shown
  int rerun_configs = 0;  ///< configurations run again
};

/// The gallery of campaign `c` in `dir` from its `records`; the media go under
/// `dir`/report_media/ (made afresh). Throws std::runtime_error when no OpenGL context can be
/// made for a re-run, IoError when a file cannot be written.
Gallery MakeGallery(const Campaign& c, const std::string& dir,
                    const std::map<int, nlohmann::json>& records, const GalleryOptions& options);

}  // namespace traytwin::apps

#include "apps/report_gallery.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <opencv2/imgproc.hpp>

#include "common/errors.h"
#include "io/frame_io.h"
#include "sim/cell.h"
#include "sim/pick_video.h"
#include "sim/renderer.h"
#include "sim/tray_run.h"

namespace traytwin::apps {

namespace fs = std::filesystem;

namespace {

// the configurations with a failed part, the lowest success rate first
std::vector<int> WorstFirst(const std::map<int, nlohmann::json>& records) {
  std::vector<std::pair<double, int>> failing;
  for (const auto& [config, r] : records) {
    if (r.contains("error")) continue;
    const auto& s = r["summary"];
    if (s["succeeded"].get<long>() < s["parts"].get<long>())
      failing.push_back({s["success_rate"].get<double>(), config});
  }
  std::sort(failing.begin(), failing.end());
  std::vector<int> out;
  for (const auto& f : failing) out.push_back(f.second);
  return out;
}

std::string HoleName(const std::array<int, 2>& hole) {
  return std::to_string(hole[0]) + "_" + std::to_string(hole[1]);
}

// The colour frame around the part in `hole` as the camera saw it (its true pose), three
// pitches across, enlarged to at least 192 pixels, with a ring around the part.
cv::Mat CropAroundHole(const sim::RunReport& rep, const std::array<int, 2>& hole) {
  const perception::Frame& frame = rep.capture.frame;
  const perception::GroundTruth& truth = rep.capture.truth;
  const auto part = std::find_if(truth.parts.begin(), truth.parts.end(),
                                 [&](const perception::PartTruth& p) { return p.hole == hole; });
  if (part == truth.parts.end() || frame.rgb.empty()) return {};
  const Eigen::Vector3d p_C = truth.X_WC.inverse() * part->top_W;
  if (p_C.z() <= 0) return {};
  const perception::CameraIntrinsics& k = frame.camera.intrinsics;
  const Eigen::Vector2d uv = k.Project(p_C);
  const double pitch_px = k.fx * rep.capture.tray.pitch / p_C.z();
  const int half = std::max(8, static_cast<int>(1.5 * pitch_px));
  const cv::Rect box = cv::Rect(static_cast<int>(uv.x()) - half, static_cast<int>(uv.y()) - half,
                                2 * half, 2 * half) &
                       cv::Rect(0, 0, frame.rgb.cols, frame.rgb.rows);
  if (box.area() == 0) return {};
  cv::Mat crop, bgr;
  const double scale = std::max(1.0, 192.0 / box.width);
  cv::resize(frame.rgb(box), crop, cv::Size(), scale, scale, cv::INTER_LINEAR);
  cv::cvtColor(crop, bgr, cv::COLOR_RGB2BGR);
  const cv::Point centre(static_cast<int>((uv.x() - box.x) * scale),
                         static_cast<int>((uv.y() - box.y) * scale));
  cv::circle(bgr, centre, static_cast<int>(0.6 * pitch_px * scale), {0, 0, 255}, 2, cv::LINE_AA);
  return bgr;
}

// Runs configuration `config` again and saves its failed parts' crops and videos; fills in
// the media of `entries` (that configuration's) and notes where the run differs.
void RerunForMedia(const Campaign& c, const std::string& dir, int config,
                   std::vector<GalleryEntry*> entries) {
  const sim::Scene scene = c.SceneOf(config);
  sim::Cell cell(scene);
  sim::Renderer renderer(cell.model());
  sim::RunOptions options;
  options.scorer = c.scorer;
  options.record_failures = true;
  const sim::RunReport rep = sim::RunTray(cell, renderer, options);
  char name[32];
  std::snprintf(name, sizeof name, "config_%05d", config);
  const fs::path folder = fs::path("report_media") / name;
  fs::create_directories(fs::path(dir) / folder);
  for (GalleryEntry* e : entries) {
    const auto run = std::find_if(rep.parts.begin(), rep.parts.end(),
                                  [&](const sim::PartRun& p) { return p.hole == e->hole; });
    if (run == rep.parts.end()) {
      e->note = "run again, the configuration has no part in this hole";
      continue;
    }
    if (run->success || sim::FailureName(run->failure) != e->reason) {
      e->note = std::string("run again: ") +
                (run->success ? "picked" : sim::FailureName(run->failure)) +
                ", not as recorded (the media show the run made now)";
    }
    const cv::Mat crop = CropAroundHole(rep, e->hole);
    if (!crop.empty()) {
      e->crop = (folder / ("hole_" + HoleName(e->hole) + ".png")).string();
      io::WriteImageFile((fs::path(dir) / e->crop).string(), crop);
    }
    if (run->recording) {
      const std::string caption = "[" + std::to_string(e->hole[0]) + ", " +
                                  std::to_string(e->hole[1]) + "] " +
                                  sim::FailureName(run->failure);
      const sim::PickVideo v = sim::WritePickVideo(
          cell, *run->recording, run->tool_yaw,
          (fs::path(dir) / folder / ("pick_" + HoleName(e->hole))).string(), caption);
      if (v.webm) {
        e->video = fs::relative(v.path, dir).string();
      } else {
        e->note += (e->note.empty() ? "" : "; ") +
                   ("no WebM encoder: the pick's frames are PNG files in " +
                    fs::relative(v.path, dir).string());
      }
    } else if (!run->success && e->note.empty()) {
      e->note = c.scorer == sim::Scorer::kPhysics
                    ? "no video: no pick of it was simulated (see the reason)"
                    : "no video: the geometric scorer decides without simulating the pick "
                      "(--scorer physics films it)";
    }
  }
}

// says of each entry without media that its configuration was not run again
Gallery WithNotes(Gallery g) {
  for (GalleryEntry& e : g.shown) {
    if (e.crop.empty() && e.video.empty() && e.note.empty())
      e.note = "not run again: the report ran the " + std::to_string(g.rerun_configs) +
               " worst configuration(s) again for their media (traytwin report --gallery N)";
  }
  return g;
}

}  // namespace

Gallery MakeGallery(const Campaign& c, const std::string& dir,
                    const std::map<int, nlohmann::json>& records, const GalleryOptions& options) {
  if (options.rerun < 0 || options.rerun > kMaxGalleryRerun)
    throw InputError("", 0, "--gallery",
                     std::to_string(options.rerun) + " is out of range; allowed [0, " +
                         std::to_string(kMaxGalleryRerun) + "]");
  Gallery g;
  const std::vector<int> worst = WorstFirst(records);
  for (const int config : worst) {
    const nlohmann::json& r = records.at(config);
    for (const auto& p : r["parts"]) {
      if (p["success"].get<bool>()) continue;
      if (static_cast<int>(g.shown.size()) >= options.max_shown) {
        ++g.rest;
        continue;
      }
      GalleryEntry e;
      e.config = config;
      e.cell = r["cell"];
      e.hole = {p["hole"][0].get<int>(), p["hole"][1].get<int>()};
      e.reason = p["reason"];
      e.detail = p.value("detail", "");
      if (p.contains("perception_reason") &&
          e.detail.find(p["perception_reason"].get<std::string>()) == std::string::npos)
        e.detail += (e.detail.empty() ? "" : "; ") + p["perception_reason"].get<std::string>();
      e.replay = ReplayCommand(c, dir, config);
      g.shown.push_back(e);
    }
  }
  std::error_code ec;
  fs::remove_all(fs::path(dir) / "report_media", ec);
  std::unique_ptr<sim::GlContext> context;
  if (options.rerun > 0 && !g.shown.empty()) {
    try {
      context = sim::GlContext::Create(options.gl);
    } catch (const std::runtime_error& e) {
      std::fprintf(stderr,
                   "traytwin report: warning: no configuration run again for the "
                   "gallery's media: %s\n",
                   e.what());
      return WithNotes(std::move(g));
    }
  }
  for (const int config : worst) {
    if (g.rerun_configs >= options.rerun) break;
    std::vector<GalleryEntry*> entries;
    for (GalleryEntry& e : g.shown) {
      if (e.config == config) entries.push_back(&e);
    }
    if (entries.empty()) break;
    std::fprintf(stderr, "traytwin report: configuration %d run again for its gallery media\n",
                 config);
    RerunForMedia(c, dir, config, entries);
    ++g.rerun_configs;
  }
  return WithNotes(std::move(g));
}

}  // namespace traytwin::apps

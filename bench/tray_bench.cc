// traytwin_tray_bench: how well and how fast the tray's pose is found (perception/
// tray_localisation.h) on rendered frames whose calibration is off, over a range of cells: the
// default one at 1 m, other distances, tilts and azimuths of the camera, a turned tray, half a
// tray of parts, thin and big parts, a 10x10 tray. One core.
//
//   traytwin_tray_bench [seeds] [cell]   (defaults: 5 seeds each, every cell)
//
// Prints a row per cell: frames found, how far off the given poses put the tray (max over the
// frames), the error of the found tray relative to the camera (its origin, millimetres; its
// rotation, degrees) as median and max, the stated 1-sigma (median), the worst error over its
// stated sigma, and the median time a frame.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <opencv2/core/utility.hpp>
#include <string>
#include <vector>

#include "perception/tray_localisation.h"
#include "sim/capture.h"
#include "sim/cell.h"
#include "sim/depth_sensor.h"
#include "sim/gl_context.h"

using namespace traytwin;

namespace {

struct BenchCell {
  const char* name;
  std::vector<sim::SceneOverride> overrides;
};

// Both poses off by 3 mm and 0.5 deg, unless a cell says otherwise.
const std::vector<sim::SceneOverride> kBoth = {{"calibration.camera_position_error_mm", "3"},
                                               {"calibration.camera_rotation_error_deg", "0.5"},
                                               {"calibration.tray_position_error_mm", "3"},
                                               {"calibration.tray_rotation_error_deg", "0.5"}};

std::vector<BenchCell> Cells() {
  auto with = [](std::vector<sim::SceneOverride> extra) {
    std::vector<sim::SceneOverride> all = kBoth;
    all.insert(all.end(), extra.begin(), extra.end());
    return all;
  };
  return {
      {"1 m, camera off",
       {{"calibration.camera_position_error_mm", "3"},
        {"calibration.camera_rotation_error_deg", "0.5"}}},
      {"1 m, tray off",
       {{"calibration.tray_position_error_mm", "3"},
        {"calibration.tray_rotation_error_deg", "0.5"}}},
      {"1 m, both off", kBoth},
      {"0.5 m", with({{"camera.distance_mm", "500"}})},
      {"1.3 m", with({{"camera.distance_mm", "1300"}})},
      {"1.6 m", with({{"camera.distance_mm", "1600"}})},
      {"tilt 0", with({{"camera.tilt_deg", "0"}})},
      {"tilt 10", with({{"camera.tilt_deg", "10"}})},
      {"tilt 40", with({{"camera.tilt_deg", "40"}})},
      {"azimuth 0", with({{"camera.azimuth_deg", "0"}})},
      {"azimuth 30", with({{"camera.azimuth_deg", "30"}})},
      {"tray yaw 30", with({{"tray.yaw_deg", "30"}})},
      {"fill 50 %", with({{"occupancy.fill_fraction", "0.5"}})},
      {"thin parts",
       with(
           {{"part.diameter_mm", "6"}, {"part.length_mm", "40"}, {"tray.hole_diameter_mm", "10"}})},
      {"big parts", with({{"part.diameter_mm", "16"},
                          {"part.length_mm", "48"},
                          {"tray.hole_diameter_mm", "19"},
                          {"tray.pitch_mm", "30"},
                          {"tray.hole_depth_mm", "20"},
                          {"tray.thickness_mm", "28"},
                          {"gripper.opening_mm", "20"},
                          {"tilt.max_deg", "8"}})},
      {"10x10, 20 mm", with({{"tray.rows", "10"}, {"tray.cols", "10"}, {"tray.pitch_mm", "20"}})},
  };
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

double Max(const std::vector<double>& v) {
  return v.empty() ? 0 : *std::max_element(v.begin(), v.end());
}

}  // namespace

int main(int argc, char** argv) {
  const int seeds = argc > 1 ? std::atoi(argv[1]) : 5;
  const std::string only = argc > 2 ? argv[2] : "";
  const std::string scene_file = std::string(TRAYTWIN_SOURCE_DIR) + "/scenes/default.yaml";
  auto gl = sim::GlContext::Create();
  cv::setNumThreads(1);
  std::printf(
      "tray localisation, scenes/default.yaml with calibration errors, seeds 1-%d, one core\n",
      seeds);
  std::printf("%-15s %5s | %11s | %6s %6s | %6s %6s | %6s %6s | %6s | %6s\n", "cell", "found",
              "given max", "mm med", "max", "deg med", "max", "sig mm", "deg", "err/sig", "ms");
  for (const BenchCell& c : Cells()) {
    if (!only.empty() && only != c.name) continue;
    std::vector<double> mm, deg, sigma_mm, sigma_deg, ratio, ms, given_mm, given_deg;
    int found = 0;
    for (int seed = 1; seed <= seeds; ++seed) {
      std::vector<sim::SceneOverride> overrides = c.overrides;
      overrides.push_back({"seed", std::to_string(seed)});
      const sim::Scene scene = sim::LoadSceneWithOverrides(scene_file, overrides, c.name);
      sim::Cell cell(scene);
      const sim::SettleReport settle = cell.Settle();
      sim::Renderer renderer(cell.model());
      const sim::Capture cap = sim::CaptureFrame(cell, renderer, &settle);
      const perception::DepthNoise noise = sim::PerceivedDepthNoise(scene.camera);
      perception::TrayLocalisation r = perception::LocaliseTray(cap.frame, cap.tray, noise);
      double best_ms = r.milliseconds;
      for (int k = 0; k < 2; ++k) {
        r = perception::LocaliseTray(cap.frame, cap.tray, noise);
        best_ms = std::min(best_ms, r.milliseconds);
      }
      if (!r.ok) {
        std::printf("  %s, seed %d: %s\n", c.name, seed, r.reason.c_str());
        continue;
      }
      ++found;
      const Eigen::Isometry3d G = (cap.truth.X_WC.inverse() * cap.truth.X_WT).inverse() *
                                  (cap.frame.camera.X_WC.inverse() * cap.tray.X_WT);
      given_mm.push_back(1e3 * G.translation().norm());
      given_deg.push_back(Eigen::AngleAxisd(G.linear()).angle() * 180 / M_PI);
      const Eigen::Isometry3d E = (cap.truth.X_WC.inverse() * cap.truth.X_WT).inverse() *
                                  (cap.frame.camera.X_WC.inverse() * r.X_WT);
      const double angle = Eigen::AngleAxisd(E.linear()).angle();
      mm.push_back(1e3 * E.translation().norm());
      deg.push_back(angle * 180 / M_PI);
      sigma_mm.push_back(1e3 * r.position_sigma);
      sigma_deg.push_back(r.rotation_sigma * 180 / M_PI);
      ratio.push_back(
          std::max(E.translation().norm() / r.position_sigma, angle / r.rotation_sigma));
      ms.push_back(best_ms);
    }
    std::printf(
        "%-15s %2d/%-2d | %4.1f mm %4.2f | %6.3f %6.3f | %6.4f %6.4f | %6.3f %6.4f | %6.1f | "
        "%6.1f\n",
        c.name, found, seeds, Max(given_mm), Max(given_deg), Median(mm), Max(mm), Median(deg),
        Max(deg), Median(sigma_mm), Median(sigma_deg), Max(ratio), Median(ms));
    std::fflush(stdout);
  }
  return 0;
}

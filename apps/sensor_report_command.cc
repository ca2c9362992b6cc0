// traytwin sensor-report: the depth models on a test bench, beside their published references.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <sstream>

#include "apps/commands.h"
#include "common/errors.h"
#include "common/input_checks.h"
#include "common/json_io.h"
#include "common/output_file.h"
#include "common/units.h"
#include "sim/capture.h"
#include "sim/cell.h"
#include "sim/depth_sensor.h"
#include "sim/gl_context.h"
#include "sim/layout.h"
#include "sim/part_geometry.h"
#include "sim/scene.h"
#include "sim/sensor_bench.h"

namespace traytwin::apps {

namespace fs = std::filesystem;

namespace {

// the plane-fit board is turned this much from square to the camera, so that its disparity
// covers every subpixel phase (a wall square to the camera would sit at one)
constexpr double kWallYaw = 10 * kPi / 180;

struct Row {
  double distance = 0;
  double expected_rms = 0;  ///< Intel's formula
  sim::PlaneFigures plane;
  sim::PartFigures parts;
  double sensor_s = 0;
};

// RMS error vs distance: Intel's formula and each model's measured figure, as an SVG.
std::string RmsPlot(const std::vector<std::pair<std::string, std::vector<Row>>>& models) {
  const double W = 640, H = 400, left = 60, right = 20, top = 20, bottom = 50;
  double z_lo = 1e9, z_hi = 0, rms_hi = 0;
  for (const auto& [name, rows] : models) {
    for (const Row& r : rows) {
      z_lo = std::min(z_lo, r.distance), z_hi = std::max(z_hi, r.distance);
      rms_hi = std::max({rms_hi, r.plane.rms, r.expected_rms});
    }
  }
  rms_hi = std::max(rms_hi * 1e3 * 1.1, 0.1);
  auto X = [&](double z) {
    return left + (z - z_lo) / std::max(1e-9, z_hi - z_lo) * (W - left - right);
  };
  auto Y = [&](double mm) { return H - bottom - mm / rms_hi * (H - top - bottom); };
  std::ostringstream s;
  s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << W << "\" height=\"" << H
    << "\" font-family=\"sans-serif\" font-size=\"12\">\n"
    << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
    << "<line x1=\"" << left << "\" y1=\"" << H - bottom << "\" x2=\"" << W - right << "\" y2=\""
    << H - bottom << "\" stroke=\"black\"/>\n"
    << "<line x1=\"" << left << "\" y1=\"" << top << "\" x2=\"" << left << "\" y2=\"" << H - bottom
    << "\" stroke=\"black\"/>\n"
    << "<text x=\"" << W / 2 << "\" y=\"" << H - 12
    << "\" text-anchor=\"middle\">distance (m)</text>\n"
    << "<text x=\"14\" y=\"" << H / 2 << "\" transform=\"rotate(-90 14 " << H / 2
    << ")\" text-anchor=\"middle\">plane-fit RMS (mm)</text>\n";
  for (int i = 0; i <= 4; ++i) {
    const double z = z_lo + i * (z_hi - z_lo) / 4, mm = i * rms_hi / 4;
    s << "<text x=\"" << X(z) << "\" y=\"" << H - bottom + 16 << "\" text-anchor=\"middle\">"
      << std::round(z * 100) / 100 << "</text>\n"
      << "<text x=\"" << left - 6 << "\" y=\"" << Y(mm) + 4 << "\" text-anchor=\"end\">"
      << std::round(mm * 10) / 10 << "</text>\n";
  }
  const char* colours[] = {"#d62728", "#1f77b4", "#2ca02c"};
  auto Polyline = [&](const std::vector<Row>& rows, bool expected, const char* colour,
                      const char* dash) {
    s << "<polyline fill=\"none\" stroke=\"" << colour
      << "\" stroke-width=\"2\" stroke-dasharray=\"" << dash << "\" points=\"";
    for (const Row& r : rows)
      s << X(r.distance) << "," << Y((expected ? r.expected_rms : r.plane.rms) * 1e3) << " ";
    s << "\"/>\n";
  };
  Polyline(models.front().second, true, "black", "6,4");
  s << "<text x=\"" << left + 10 << "\" y=\"" << top + 14
    << "\">dashed: Intel's z^2 subpixel / (fx b)</text>\n";
  for (size_t k = 0; k < models.size(); ++k) {
    Polyline(models[k].second, false, colours[k % 3], "none");
    s << "<text x=\"" << left + 10 << "\" y=\"" << top + 30 + 16 * k << "\" fill=\""
      << colours[k % 3] << "\">" << models[k].first << "</text>\n";
  }
  s << "</svg>\n";
  return s.str();
}

// {"1px": rho, "2px": ...}
nlohmann::json Correlations(const sim::PlaneFigures& plane) {
  nlohmann::json j;
  for (size_t i = 0; i < sim::kNoiseLags.size(); ++i)
    j[std::to_string(sim::kNoiseLags[i]) + "px"] = plane.correlation[i];
  return j;
}

std::string Num(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

}  // namespace

int SensorReport(const SensorReportArgs& args) {
  std::vector<sim::DepthModel> measured;
  for (const std::string& name : args.models) {
    const std::optional<sim::DepthModel> model = sim::DepthModelNamed(name);
    if (!model || *model == sim::DepthModel::kIdeal) {
      throw InputError("", 0, "--models", "'" + Excerpt(name) + "' is not one of: d415, stereo");
    }
    measured.push_back(*model);
  }
  if (measured.empty()) measured = {sim::DepthModel::kD415, sim::DepthModel::kStereo};
  sim::Scene scene = LoadSceneWithSetFlags(args.scene, args.overrides);
  ApplySeed(args.seed, &scene);
  for (double z : args.distances_m) {
    if (!(z >= 0.2 && z <= 5.0)) {
      throw InputError("", 0, "--distances-mm",
                       Num(z * 1e3, 0) + " is outside the allowed range [200, 5000]");
    }
  }
  CheckOutputFlag("--out", (fs::path(args.out) / "sensor_report.json").string());
  const sim::PartGeometry geometry =
      sim::ResolvePartGeometry(scene.part, scene.base_dir, args.scene, 0);
  auto gl = sim::GlContext::Create(GlBackendFlag(args.gl));
  const double fx = sim::CameraIntrinsicsOf(scene.camera).fx;
  // Intel's formula with the D415's figures (camera.noise) and the baseline of the model's head
  auto Intel = [&](sim::DepthModel model) {
    sim::DepthNoiseConfig intel = scene.camera.noise;
    if (model == sim::DepthModel::kStereo) intel.baseline = scene.camera.stereo.baseline;
    return intel;
  };

  std::vector<std::pair<std::string, std::vector<Row>>> models;
  for (sim::DepthModel model : measured) {
    sim::CameraConfig camera = scene.camera;
    camera.depth_model = model;
    const sim::DepthNoiseConfig intel = Intel(model);
    std::vector<Row> rows;
    for (double z : args.distances_m) {
      Row row;
      row.distance = z;
      row.expected_rms = sim::StereoDepthSigma(z, fx, intel);
      sim::BenchTarget board;
      board.distance = z;
      board.board_color = scene.tray.color;
      sim::BenchTarget wall = board;
      wall.board_yaw = kWallYaw;
      const sim::BenchFrame plane =
          sim::RenderBench(camera, wall, static_cast<uint64_t>(scene.seed));
      row.plane = sim::MeasurePlane(plane, camera.depth_unit, fx);
      sim::BenchTarget parts = board;
      parts.parts = sim::PartGrid(5, 7, scene.tray.pitch);
      parts.part_radius = geometry.dims.radius;
      parts.part_height = std::max(1e-3, geometry.dims.length - scene.tray.hole_depth);
      parts.part_color = scene.part.color;
      const sim::BenchFrame with_parts =
          sim::RenderBench(camera, parts, static_cast<uint64_t>(scene.seed));
      row.parts = sim::MeasureParts(with_parts, parts, camera.depth_unit, fx);
      row.sensor_s = plane.sensor_s;
      rows.push_back(row);
      std::printf(
          "  %-6s z %.2f m: plane RMS %.2f mm (Intel %.2f), fill %.1f %%, noise correlation %.2f "
          "at 1 px, "
          "%.2f at 4 px; parts fill %.1f %%, board %.1f %%, fattening %.2f px, %.1f samples across "
          "(max %d)\n",
          sim::DepthModelName(model), z, row.plane.rms * 1e3, row.expected_rms * 1e3,
          100 * row.plane.fill_rate, row.plane.correlation[0], row.plane.correlation[2],
          100 * row.parts.part_fill_rate, 100 * row.parts.board_fill_rate,
          row.parts.edge_fattening_px, row.parts.samples_across, row.parts.samples_across_max);
      std::fflush(stdout);
    }
    models.emplace_back(sim::DepthModelName(model), rows);
  }

  // the cell's own frame under each model, against the ideal model's frame of the same tray
  // (not with --bench-only)
  std::vector<std::pair<std::string, sim::CellFrameFigures>> cell_figures;
  if (!args.bench_only) {
    Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity(), X_WT = Eigen::Isometry3d::Identity();
    auto CellFrame = [&](sim::DepthModel model, cv::Mat* truth, sim::Capture* out) {
      sim::Scene s = scene;
      s.camera.depth_model = model;
      sim::Cell cell(s);
      cell.Settle();
      sim::Renderer renderer(cell.model());
      *out = sim::CaptureFrame(cell, renderer, nullptr, false);
      X_WT = cell.layout().X_WT;
      X_WC = sim::CameraPose(s.camera, X_WT);  // the true pose, whatever the calibration error
      if (truth) {
        // the exact planar depth: the ideal model's, to its depth unit
        out->frame.depth.convertTo(*truth, CV_32F, s.camera.depth_unit);
      }
    };
    cv::Mat truth;
    sim::Capture ideal;
    CellFrame(sim::DepthModel::kIdeal, &truth, &ideal);
    const Eigen::Isometry3d X_CW = X_WC.inverse();
    const Eigen::Vector3d n_C = X_CW.linear() * X_WT.linear().col(2);
    const double offset = n_C.dot(X_CW * X_WT.translation());
    for (sim::DepthModel model : measured) {
      sim::Capture cap;
      CellFrame(model, nullptr, &cap);
      const sim::CellFrameFigures f =
          sim::MeasureCellFrame(cap.frame.depth, truth, ideal.frame.mask, scene.camera.depth_unit,
                                fx, Intel(model), n_C, offset);
      std::printf(
          "  %-6s the cell's frame: fill on parts %.1f %%, on the tray's top %.1f %%; part samples "
          "off the exact "
          "depth by %.2f mm (median), %.2f mm (p90), %.1f %% within 3 sigma\n",
          sim::DepthModelName(model), 100 * f.part_fill_rate, 100 * f.tray_fill_rate,
          1e3 * f.part_error_p50, 1e3 * f.part_error_p90, 100 * f.part_within_3_sigma);
      cell_figures.emplace_back(sim::DepthModelName(model), f);
    }
  }

  nlohmann::json out;
  out["scene"] = args.scene;
  out["seed"] = scene.seed;
  out["fx_px"] = fx;
  out["part"] = {
      {"diameter_mm", 2e3 * geometry.dims.radius},
      {"stands_out_mm", 1e3 * std::max(1e-3, geometry.dims.length - scene.tray.hole_depth)},
      {"pixels_across_at_1m", 2 * geometry.dims.radius * fx}};
  out["references"] = {
      {"rms", "Intel D400 tuning guide: RMS = z^2 subpixel / (fx baseline), subpixel " +
                  Num(scene.camera.noise.subpixel_px, 2) + " px"},
      {"fill_rate", "Intel D400 tuning guide: share of the region of interest's pixels with depth"},
      {"samples_across",
       "the paper's real cell: up to 11 depth samples across a 1 cm part at 1 m"}};
  for (const auto& [name, rows] : models) {
    nlohmann::json list = nlohmann::json::array();
    for (const Row& r : rows) {
      list.push_back({{"distance_mm", r.distance * 1e3},
                      {"plane_rms_mm", r.plane.rms * 1e3},
                      {"intel_rms_mm", r.expected_rms * 1e3},
                      {"plane_fill_rate", r.plane.fill_rate},
                      {"plane_bias_mm", r.plane.bias * 1e3},
                      {"noise_correlation", Correlations(r.plane)},
                      {"part_fill_rate", r.parts.part_fill_rate},
                      {"board_fill_rate", r.parts.board_fill_rate},
                      {"edge_fattening_px", r.parts.edge_fattening_px},
                      {"samples_across", r.parts.samples_across},
                      {"samples_across_max", r.parts.samples_across_max},
                      {"sensor_ms", r.sensor_s * 1e3}});
    }
    out["models"][name] = list;
  }
  for (const auto& [name, f] : cell_figures) {
    out["cell_frame"][name] = {{"part_fill_rate", f.part_fill_rate},
                               {"tray_fill_rate", f.tray_fill_rate},
                               {"part_error_p50_mm", 1e3 * f.part_error_p50},
                               {"part_error_p90_mm", 1e3 * f.part_error_p90},
                               {"part_within_3_sigma", f.part_within_3_sigma}};
  }
  fs::create_directories(args.out);
  WriteJsonFile((fs::path(args.out) / "sensor_report.json").string(), out);
  WriteOutputFile((fs::path(args.out) / "rms_vs_distance.svg").string(), RmsPlot(models));

  std::ostringstream md;
  md << "# Depth sensor report: " << args.scene << "\n\n"
     << "A flat board of the tray's colour faces the camera; parts of the scene's colour and "
        "diameter stand "
     << Num(1e3 * std::max(1e-3, geometry.dims.length - scene.tray.hole_depth), 1)
     << " mm out of it (what stands out of a hole). fx " << Num(fx, 1) << " px; a part is "
     << Num(2 * geometry.dims.radius * fx, 1) << " px across at 1 m.\n\n"
     << "References: plane-fit RMS, Intel's formula z^2 subpixel / (fx b) with subpixel "
     << Num(scene.camera.noise.subpixel_px, 2)
     << " px; fill rate as in Intel's tuning guide (share of the "
     << "central 40 % region with depth); the paper's real cell saw up to 11 samples across a 1 cm "
        "part at 1 m.\n\n"
     << "![RMS vs distance](rms_vs_distance.svg)\n\n"
     << "| model | distance (m) | plane RMS (mm) | Intel RMS (mm) | ratio | plane fill | part fill "
        "| board fill "
        "| noise correlation 1 / 4 px | edge fattening (px) | samples across (mean / max) | sensor "
        "(ms) |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& [name, rows] : models) {
    for (const Row& r : rows) {
      md << "| " << name << " | " << Num(r.distance, 2) << " | " << Num(r.plane.rms * 1e3, 2)
         << " | " << Num(r.expected_rms * 1e3, 2) << " | " << Num(r.plane.rms / r.expected_rms, 2)
         << " | " << Num(100 * r.plane.fill_rate, 1) << " % | "
         << Num(100 * r.parts.part_fill_rate, 1) << " % | " << Num(100 * r.parts.board_fill_rate, 1)
         << " % | " << Num(r.plane.correlation[0], 2) << " / " << Num(r.plane.correlation[2], 2)
         << " | " << Num(r.parts.edge_fattening_px, 2) << " | " << Num(r.parts.samples_across, 1)
         << " / " << r.parts.samples_across_max << " | " << Num(r.sensor_s * 1e3, 0) << " |\n";
    }
  }
  if (!cell_figures.empty()) {
    md << "\nThe cell's own frame (the scene's tray and camera, seed " << scene.seed
       << "), against the ideal model's frame of the same tray:\n\n"
       << "| model | fill on parts | fill on the tray's top | part samples off the exact depth, "
          "median / p90 (mm) "
          "| within 3 sigma of Intel's formula |\n|---|---|---|---|---|\n";
    for (const auto& [name, f] : cell_figures) {
      md << "| " << name << " | " << Num(100 * f.part_fill_rate, 1) << " % | "
         << Num(100 * f.tray_fill_rate, 1) << " % | " << Num(1e3 * f.part_error_p50, 2) << " / "
         << Num(1e3 * f.part_error_p90, 2) << " | " << Num(100 * f.part_within_3_sigma, 1)
         << " % |\n";
    }
  }
  WriteOutputFile((fs::path(args.out) / "sensor_report.md").string(), md.str());
  std::printf("  wrote %s/: sensor_report.md sensor_report.json rms_vs_distance.svg\n",
              args.out.c_str());
  return kOk;
}

}  // namespace traytwin::apps

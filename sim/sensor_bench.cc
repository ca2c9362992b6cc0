#include "sim/sensor_bench.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "common/units.h"
#include "sim/depth_sensor.h"
#include "sim/layout.h"
#include "sim/mjcf_builder.h"
#include "sim/mujoco_runtime.h"
#include "sim/renderer.h"
#include "sim/stereo_depth.h"

namespace traytwin::sim {
namespace {

std::string V3(double x, double y, double z) {
  std::ostringstream s;
  s.precision(9);
  s << x << " " << y << " " << z;
  return s.str();
}

std::string Rgba(const Eigen::Vector3d& c) { return V3(c.x(), c.y(), c.z()) + " 1"; }

// Correlation of the residuals from the plane (normal n through `mean`) of samples kNoiseLags
// apart along rows and columns, over the pairs that both have depth.
std::array<double, 4> ResidualCorrelation(const cv::Mat& depth, double depth_unit, double fx,
                                          double cx, double cy, const Eigen::Vector3d& n,
                                          const Eigen::Vector3d& mean) {
  cv::Mat residual(depth.size(), CV_64FC1);
  cv::Mat valid(depth.size(), CV_8UC1);
  for (int r = 0; r < depth.rows; ++r) {
    for (int c = 0; c < depth.cols; ++c) {
      const uint16_t d = depth.at<uint16_t>(r, c);
      valid.at<uint8_t>(r, c) = d > 0;
      const double Z = d * depth_unit;
      residual.at<double>(r, c) =
          d ? n.dot(Eigen::Vector3d((c - cx) / fx * Z, (r - cy) / fx * Z, Z) - mean) : 0;
    }
  }
  std::array<double, 4> out{};
  for (size_t i = 0; i < kNoiseLags.size(); ++i) {
    const int k = kNoiseLags[i];
    double sab = 0, saa = 0, sbb = 0;
    for (int r = 0; r < depth.rows; ++r) {
      for (int c = 0; c < depth.cols; ++c) {
        if (!valid.at<uint8_t>(r, c)) continue;
        const double a = residual.at<double>(r, c);
        for (const auto& [dr, dc] : {std::pair{0, k}, std::pair{k, 0}}) {
          if (r + dr >= depth.rows || c + dc >= depth.cols || !valid.at<uint8_t>(r + dr, c + dc))
            continue;
          const double b = residual.at<double>(r + dr, c + dc);
          sab += a * b, saa += a * a, sbb += b * b;
        }
      }
    }
    out[i] = saa > 0 && sbb > 0 ? sab / std::sqrt(saa * sbb) : 0;
  }
  return out;
}

}  // namespace

std::vector<Eigen::Vector2d> PartGrid(int rows, int cols, double spacing) {
  std::vector<Eigen::Vector2d> parts;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      parts.emplace_back((c - 0.5 * (cols - 1)) * spacing, (r - 0.5 * (rows - 1)) * spacing);
    }
  }
  return parts;
}

std::string BenchMjcf(const CameraConfig& camera, const BenchTarget& t) {
  // the colour camera at height `distance` above the board's face (z = 0), looking down; image
  // x is world x and image y (down) is world -y
  const double z0 = t.distance;
  const double znear = std::min(camera.znear, 0.05), zfar = std::max(camera.zfar, z0 + 0.5);
  const double fovy = camera.fovy * 180 / kPi;
  std::ostringstream out;
  out.precision(9);
  out << "<mujoco model=\"depth_bench\">\n  <compiler angle=\"radian\"/>\n"
      << "  <statistic extent=\"1\" center=\"0 0 0\"/>\n  <visual>\n"
      << "    <global offwidth=\"" << camera.width << "\" offheight=\"" << camera.height
      << "\" fovy=\"" << fovy << "\"/>\n"
      << "    <quality offsamples=\"0\" shadowsize=\"0\"/>\n"
      << "    <map znear=\"" << znear << "\" zfar=\"" << zfar << "\"/>\n"
      << "    <headlight ambient=\"0.25 0.25 0.25\" diffuse=\"0.25 0.25 0.25\" specular=\"0.1 0.1 "
         "0.1\"/>\n"
      << "  </visual>\n  <asset>\n"
      << "    <material name=\"board\" rgba=\"" << Rgba(t.board_color) << "\" specular=\"0.2\"/>\n"
      << "    <material name=\"part\" rgba=\"" << Rgba(t.part_color) << "\" specular=\"0.3\"/>\n"
      << "    <material name=\"bar\" rgba=\"0.3 0.3 0.3 1\"/>\n  </asset>\n  <worldbody>\n"
      << "    <light directional=\"true\" pos=\"0 0 3\" dir=\"0 0 -1\" diffuse=\"0.6 0.6 0.6\"/>\n"
      << "    <geom name=\"board\" type=\"box\" size=\"" << V3(4 * z0 + 1, 4 * z0 + 1, 0.005)
      << "\" pos=\"" << V3(0.005 * std::sin(t.board_yaw), 0, -0.005 * std::cos(t.board_yaw))
      << "\" euler=\"0 " << t.board_yaw << " 0\" material=\"board\"/>\n";
  for (size_t k = 0; k < t.parts.size(); ++k) {
    out << "    <geom name=\"part_" << k << "\" type=\"cylinder\" size=\"" << t.part_radius << " "
        << 0.5 * t.part_height << "\" pos=\""
        << V3(t.parts[k].x(), -t.parts[k].y(), 0.5 * t.part_height) << "\" material=\"part\"/>\n";
  }
  if (t.bar_x) {
    out << "    <geom name=\"bar\" type=\"box\" size=\"" << V3(0.5 * t.bar_width, 4 * z0 + 1, 0.002)
        << "\" pos=\"" << V3(*t.bar_x, 0, z0 - t.bar_distance) << "\" material=\"bar\"/>\n";
  }
  auto Camera = [&](const char* name, double x) {
    out << "    <camera name=\"" << name << "\" pos=\"" << V3(x, 0, z0)
        << "\" xyaxes=\"1 0 0 0 1 0\" fovy=\"" << fovy << "\"/>\n";
  };
  Camera(mjcf_names::kCamera, 0);
  if (camera.depth_model == DepthModel::kStereo) {
    const StereoConfig& st = camera.stereo;
    Camera(mjcf_names::kIrLeft, -st.color_offset);
    Camera(mjcf_names::kIrRight, st.baseline - st.color_offset);
    Camera(mjcf_names::kProjector, st.projector_offset - st.color_offset);
  }
  out << "  </worldbody>\n</mujoco>\n";
  return out.str();
}

BenchFrame RenderBench(const CameraConfig& camera, const BenchTarget& target, uint64_t seed) {
  const ModelPtr model = LoadModelFromXml(BenchMjcf(camera, target));
  const mjModel* m = model.get();
  const DataPtr data = MakeData(m);
  mj_forward(m, data.get());
  Renderer renderer(m);
  const int id = RequireId(m, mjOBJ_CAMERA, mjcf_names::kCamera);
  std::vector<uint16_t> geom_part(m->ngeom, 0);
  for (size_t k = 0; k < target.parts.size(); ++k) {
    geom_part[RequireId(m, mjOBJ_GEOM, "part_" + std::to_string(k))] = static_cast<uint16_t>(k + 1);
  }
  BenchFrame f;
  renderer.RenderDepthAndInstances(data.get(), id, geom_part, &f.truth, &f.parts);
  const double fx = CameraIntrinsicsOf(camera).fx;
  const auto t0 = std::chrono::steady_clock::now();
  if (camera.depth_model == DepthModel::kStereo) {
    f.depth = SimulateStereoDepth(m, data.get(), renderer, camera, fx, seed, &f.stereo);
  } else {
    const cv::Mat rgb = renderer.RenderRgb(data.get(), id);
    f.depth = SimulateDepth(f.truth, rgb, camera, fx, seed);
  }
  f.sensor_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return f;
}

PlaneFigures MeasurePlane(const BenchFrame& frame, double depth_unit, double fx,
                          double roi_fraction) {
  const int W = frame.depth.cols, H = frame.depth.rows;
  const cv::Rect roi(static_cast<int>(0.5 * (1 - roi_fraction) * W),
                     static_cast<int>(0.5 * (1 - roi_fraction) * H),
                     static_cast<int>(roi_fraction * W), static_cast<int>(roi_fraction * H));
  const double cx = 0.5 * (W - 1), cy = 0.5 * (H - 1);
  std::vector<Eigen::Vector3d> points;
  double truth_sum = 0;
  for (int r = roi.y; r < roi.y + roi.height; ++r) {
    const uint16_t* d = frame.depth.ptr<uint16_t>(r);
    const float* z = frame.truth.ptr<float>(r);
    for (int c = roi.x; c < roi.x + roi.width; ++c) {
      truth_sum += z[c];
      if (d[c] == 0) continue;
      const double Z = d[c] * depth_unit;
      points.emplace_back((c - cx) / fx * Z, (r - cy) / fx * Z, Z);
    }
  }
  PlaneFigures p;
  p.fill_rate = double(points.size()) / roi.area();
  if (points.size() < 3) return p;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& x : points) mean += x;
  mean /= points.size();
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& x : points) C += (x - mean) * (x - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(C);
  p.rms = std::sqrt(std::max(0.0, eig.eigenvalues()(0)) / points.size());
  p.bias = mean.z() - truth_sum / roi.area();
  p.correlation = ResidualCorrelation(frame.depth(roi), depth_unit, fx, cx - roi.x, cy - roi.y,
                                      eig.eigenvectors().col(0), mean);
  return p;
}

PartFigures MeasureParts(const BenchFrame& frame, const BenchTarget& target, double depth_unit,
                         double fx) {
  PartFigures fig;
  const int W = frame.depth.cols, H = frame.depth.rows;
  // a sample is the part's when it is nearer than halfway between the part's top and the board
  const double middle = target.distance - 0.5 * target.part_height;
  auto Near = [&](uint16_t d) { return d > 0 && d * depth_unit < middle; };
  const double radius_px = target.part_radius * fx / target.distance;
  const int reach = static_cast<int>(std::ceil(3 * radius_px));
  // each board pixel's distance to the nearest part; the rate at which noise alone reports a
  // part's depth on the board, from the pixels two to three radii from every part
  cv::Mat dist;
  cv::distanceTransform(frame.parts == 0, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  long far_px = 0, far_near = 0;
  for (int r = 0; r < H; ++r) {
    const float* t = dist.ptr<float>(r);
    const uint16_t* d = frame.depth.ptr<uint16_t>(r);
    for (int c = 0; c < W; ++c) {
      if (t[c] < 2 * radius_px || t[c] > 3 * radius_px) continue;
      ++far_px;
      far_near += Near(d[c]);
    }
  }
  const double noise_rate = far_px ? double(far_near) / far_px : 0.0;
  long part_px = 0, part_valid = 0, board_px = 0, board_valid = 0;
  double fattening_sum = 0, across_sum = 0;
  for (size_t k = 0; k < target.parts.size(); ++k) {
    const uint16_t id = static_cast<uint16_t>(k + 1);
    int x0 = W, y0 = H, x1 = -1, y1 = -1;
    for (int r = 0; r < H; ++r) {
      const uint16_t* p = frame.parts.ptr<uint16_t>(r);
      for (int c = 0; c < W; ++c) {
        if (p[c] == id)
          x0 = std::min(x0, c), x1 = std::max(x1, c), y0 = std::min(y0, r), y1 = std::max(y1, r);
      }
    }
    if (x1 < 0) continue;
    ++fig.parts;
    long outline = 0, band = 0, fattened = 0;
    int across_best = 0;
    for (int r = std::max(0, y0 - reach); r <= std::min(H - 1, y1 + reach); ++r) {
      const uint16_t* p = frame.parts.ptr<uint16_t>(r);
      const uint16_t* d = frame.depth.ptr<uint16_t>(r);
      const float* t = dist.ptr<float>(r);
      int across = 0;
      for (int c = std::max(0, x0 - reach); c <= std::min(W - 1, x1 + reach); ++c) {
        across += Near(d[c]);
        if (p[c] == id) {
          ++part_px;
          part_valid += d[c] > 0;
          const bool edge = c == 0 || c == W - 1 || r == 0 || r == H - 1 || p[c - 1] != id ||
                            p[c + 1] != id || frame.parts.ptr<uint16_t>(r - 1)[c] != id ||
                            frame.parts.ptr<uint16_t>(r + 1)[c] != id;
          outline += edge;
        } else if (p[c] == 0) {
          ++board_px;
          board_valid += d[c] > 0;
          if (t[c] <= radius_px) {
            ++band;
            fattened += Near(d[c]);
          }
        }
      }
      across_best = std::max(across_best, across);
    }
    fattening_sum += outline > 0 ? (fattened - noise_rate * band) / outline : 0.0;
    across_sum += across_best;
    fig.samples_across_max = std::max(fig.samples_across_max, across_best);
  }
  if (fig.parts == 0) return fig;
  fig.part_fill_rate = part_px ? double(part_valid) / part_px : 0;
  fig.board_fill_rate = board_px ? double(board_valid) / board_px : 0;
  fig.edge_fattening_px = fattening_sum / fig.parts;
  fig.samples_across = across_sum / fig.parts;
  return fig;
}

CellFrameFigures MeasureCellFrame(const cv::Mat& depth, const cv::Mat& truth, const cv::Mat& parts,
                                  double depth_unit, double fx, const DepthNoiseConfig& intel,
                                  const Eigen::Vector3d& n, double offset) {
  CellFrameFigures fig;
  const int W = depth.cols, H = depth.rows;
  const double cx = 0.5 * (W - 1), cy = 0.5 * (H - 1);
  long part_px = 0, part_valid = 0, tray_px = 0, tray_valid = 0, within = 0;
  std::vector<double> errors;
  for (int r = 0; r < H; ++r) {
    const uint16_t* d = depth.ptr<uint16_t>(r);
    const float* z = truth.ptr<float>(r);
    const uint16_t* p = parts.ptr<uint16_t>(r);
    for (int c = 0; c < W; ++c) {
      if (!(z[c] > 0)) continue;
      if (p[c]) {
        ++part_px;
        if (d[c] == 0) continue;
        ++part_valid;
        const double e = std::fabs(d[c] * depth_unit - z[c]);
        errors.push_back(e);
        within += e <= 3 * StereoDepthSigma(z[c], fx, intel);
        continue;
      }
      // on the top face: the exact point within half a millimetre of its plane, or within the
      // depth unit the exact frame was quantised to
      const Eigen::Vector3d x((c - cx) / fx * z[c], (r - cy) / fx * z[c], z[c]);
      if (std::fabs(n.dot(x) - offset) > std::max(5e-4, depth_unit)) continue;
      ++tray_px;
      tray_valid += d[c] > 0;
    }
  }
  fig.part_fill_rate = part_px ? double(part_valid) / part_px : 0;
  fig.tray_fill_rate = tray_px ? double(tray_valid) / tray_px : 0;
  if (!errors.empty()) {
    std::sort(errors.begin(), errors.end());
    fig.part_error_p50 = errors[errors.size() / 2];
    fig.part_error_p90 = errors[errors.size() * 9 / 10];
    fig.part_within_3_sigma = double(within) / errors.size();
  }
  return fig;
}

}  // namespace traytwin::sim

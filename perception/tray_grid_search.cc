// Coarse in-plane placement of the tray on its measured top plane: the hole grid's phase from
// the depth points folded modulo the pitch, the multiple of the pitch from the outline.
//
// A point on the top face lies outside every hole's circle, a point below the face inside one
// (a wall, a floor, the lower end of a part; the table lies beyond the window used). Folded
// modulo the pitch, the right phase puts the points below inside the circle and the face's
// points outside it, whatever hides which part of each hole; the grid's offset can be anything.

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/errors.h"
#include "perception/tray_localisation_internal.h"

namespace traytwin::perception::tray_internal {
namespace {

struct Flat {
  float x, y;
};

// Points of the top face, below it and (where `above` is given) above it, in-plane coordinates
// of the tray frame of `X_CT`.
void Classify(const std::vector<DepthPoint>& points, const Eigen::Isometry3d& X_CT,
              double inlier_sigmas, std::vector<Flat>* on, std::vector<Flat>* below,
              std::vector<Flat>* above = nullptr) {
  const Eigen::Isometry3f X_TC = X_CT.inverse().cast<float>();
  const Eigen::Vector3d normal = X_CT.linear().col(2);
  for (const DepthPoint& p : points) {
    const Eigen::Vector3f q = X_TC * p.p_C;
    const double reach = inlier_sigmas * NormalSigma(p, normal);
    if (std::abs(q.z()) <= reach)
      on->push_back({q.x(), q.y()});
    else if (q.z() < -reach)
      below->push_back({q.x(), q.y()});
    else if (above)
      above->push_back({q.x(), q.y()});
  }
}

// The phase histograms turned by `yaw` and their correlation with the hole's circle.
// The score of a phase: the points below inside the hole's circle, less the face's points inside
// it, plus the face's points in the ring around it out to the cell's inscribed circle (each kind
// as a share of its points). Without the ring the score would not change as the circle slides
// into what the parts hide beyond each hole's far rim; with it, it falls as the ring's near side
// leaves the face seen in front of each hole.
class PhaseSearch {
 public:
  PhaseSearch(const TrayShape& shape, double bin, Eigen::Vector2d window)
      : shape_(shape), window_(window) {
    bins_ = static_cast<int>(std::clamp(std::round(shape.pitch / bin), 8.0, 64.0));
    bin_ = shape.pitch / bins_;
    hole_ = MakeCircle(shape.radius / bin_);
    cell_ = MakeCircle(0.5 * bins_ - 0.5);
  }
  double bin() const { return bin_; }

  // Best score over the phases at `yaw`; its phase (hole centre, in [0, pitch)^2). What stands
  // above the face (`above`: the parts) counts as the holes' as what lies below it does.
  double Best(const std::vector<Flat>& on, const std::vector<Flat>& below,
              const std::vector<Flat>& above, double yaw, Eigen::Vector2d* phase) const {
    std::vector<double> inner(bins_ * bins_, 0.0), outer(bins_ * bins_, 0.0);
    Accumulate(on, yaw, -2, &inner);
    Accumulate(below, yaw, +1, &inner);
    Accumulate(above, yaw, +1, &inner);
    Accumulate(on, yaw, +1, &outer);
    const std::vector<double> inner_sums = RowSums(inner), outer_sums = RowSums(outer);
    std::vector<double> score(bins_ * bins_, 0.0);
    int best = 0;
    for (int by = 0; by < bins_; ++by) {
      for (int bx = 0; bx < bins_; ++bx) {
        const double s = Sum(inner_sums, hole_, bx, by) + Sum(outer_sums, cell_, bx, by);
        score[by * bins_ + bx] = s;
        if (s > score[best]) best = by * bins_ + bx;
      }
    }
    const int bx = best % bins_, by = best / bins_;
    auto at = [&](int x, int y) { return score[Wrap(y) * bins_ + Wrap(x)]; };
    const double dx = Vertex(at(bx - 1, by), at(bx, by), at(bx + 1, by));
    const double dy = Vertex(at(bx, by - 1), at(bx, by), at(bx, by + 1));
    *phase = {(bx + 0.5 + dx) * bin_, (by + 0.5 + dy) * bin_};
    return score[best];
  }

  // Vertex of the parabola through three equally spaced values, in steps from the middle.
  static double Vertex(double a, double b, double c) {
    const double curvature = a - 2 * b + c;
    return curvature < 0 ? std::clamp(0.5 * (a - c) / curvature, -0.5, 0.5) : 0.0;
  }

 private:
  using Circle = std::vector<std::pair<int, int>>;  // row of bins, half width

  // A circle of `r` bins as a half width for each row of bins.
  static Circle MakeCircle(double r) {
    Circle c;
    for (int j = -static_cast<int>(r); j <= static_cast<int>(r); ++j) {
      c.push_back({j, static_cast<int>(std::floor(std::sqrt(r * r - j * j)))});
    }
    return c;
  }

  // Sums along each row of bins, over three periods, so that a run is a difference of two.
  std::vector<double> RowSums(const std::vector<double>& density) const {
    const int stride = 3 * bins_ + 1;
    std::vector<double> prefix(bins_ * stride);
    for (int y = 0; y < bins_; ++y) {
      double sum = 0;
      for (int x = 0; x < 3 * bins_; ++x) {
        prefix[y * stride + x] = sum;
        sum += density[y * bins_ + x % bins_];
      }
      prefix[y * stride + 3 * bins_] = sum;
    }
    return prefix;
  }

  double Sum(const std::vector<double>& prefix, const Circle& circle, int bx, int by) const {
    const int stride = 3 * bins_ + 1;
    double s = 0;
    for (const auto& [j, half] : circle) {
      const double* row = &prefix[Wrap(by + j) * stride + bins_ + bx];
      s += row[half + 1] - row[-half];
    }
    return s;
  }

  int Wrap(int i) const { return ((i % bins_) + bins_) % bins_; }

  // Adds `sign` / count for each point inside the window, at its phase.
  void Accumulate(const std::vector<Flat>& points, double yaw, double sign,
                  std::vector<double>* density) const {
    const double c = std::cos(yaw), s = std::sin(yaw);
    const double ox = 0.5 * (shape_.cols - 1) * shape_.pitch;
    const double oy = 0.5 * (shape_.rows - 1) * shape_.pitch;
    std::vector<int> cells;
    cells.reserve(points.size());
    for (const Flat& p : points) {
      const double x = c * p.x + s * p.y, y = -s * p.x + c * p.y;
      if (std::abs(x) > window_.x() || std::abs(y) > window_.y()) continue;
      const int ix = Wrap(static_cast<int>(std::floor((x + ox) / bin_)));
      const int iy = Wrap(static_cast<int>(std::floor((y + oy) / bin_)));
      cells.push_back(iy * bins_ + ix);
    }
    if (cells.empty()) return;
    const double w = sign / cells.size();
    for (int cell : cells) (*density)[cell] += w;
  }

  const TrayShape& shape_;
  Eigen::Vector2d window_;
  int bins_ = 0;
  double bin_ = 0;
  Circle hole_, cell_;
};

// Which multiple of the pitch, (kx, ky), puts the outline on the tray: top-face points inside the
// outline less those outside it, less points below where the outline has its face (a side face,
// the table beyond the tray); the grid turned by `yaw` and moved by `phase` (in-plane, T).
// Empty reason when one place leads the others by the contrast the options ask for.
std::string FixPitchMultiple(const std::vector<Flat>& on, const std::vector<Flat>& below,
                             const TrayShape& shape, double yaw, const Eigen::Vector2d& phase,
                             double max_offset, double band, const TrayLocalisationOptions& options,
                             int* kx, int* ky, int* best_score = nullptr) {
  // no outline to tell: the calibration is trusted to half a pitch
  if (!shape.outline_known) {
    *kx = *ky = 0;
    return "";
  }
  const double c = std::cos(yaw), s = std::sin(yaw);
  const int reach = static_cast<int>(std::ceil(max_offset / shape.pitch + 0.5));
  const int side = 2 * reach + 1;
  std::vector<int> inside(side * side, 0), score(side * side, 0);
  auto shifts = [&](const Flat& p, auto&& count) {
    const double x = c * p.x + s * p.y - phase.x(), y = -s * p.x + c * p.y - phase.y();
    for (int j = -reach; j <= reach; ++j) {
      for (int i = -reach; i <= reach; ++i) {
        count((j + reach) * side + i + reach, x - i * shape.pitch, y - j * shape.pitch);
      }
    }
  };
  for (const Flat& p : on) {
    shifts(p, [&](int k, double x, double y) {
      if (std::abs(x) <= shape.half.x() && std::abs(y) <= shape.half.y()) ++inside[k];
    });
  }
  // (a hole's distance is the same one pitch over; only the grid's edge moves with the shift)
  const Eigen::Vector2d grid(0.5 * shape.cols * shape.pitch, 0.5 * shape.rows * shape.pitch);
  const Eigen::Vector2d face = shape.half.array() - band;
  for (const Flat& p : below) {
    const double hx = c * p.x + s * p.y - phase.x() + 0.5 * (shape.cols - 1) * shape.pitch;
    const double hy = -s * p.x + c * p.y - phase.y() + 0.5 * (shape.rows - 1) * shape.pitch;
    const bool in_hole =
        std::hypot(hx - shape.pitch * std::round(hx / shape.pitch),
                   hy - shape.pitch * std::round(hy / shape.pitch)) <= shape.radius + band;
    shifts(p, [&](int k, double x, double y) {
      if (std::abs(x) > face.x() || std::abs(y) > face.y()) return;
      if (!(in_hole && std::abs(x) < grid.x() && std::abs(y) < grid.y())) --score[k];
    });
  }
  const int n_on = static_cast<int>(on.size());
  for (int k = 0; k < side * side; ++k) score[k] += 2 * inside[k] - n_on;
  int first = 0, second = -1;
  for (int i = 1; i < side * side; ++i) {
    if (score[i] > score[first]) {
      second = first;
      first = i;
    } else if (second < 0 || score[i] > score[second]) {
      second = i;
    }
  }
  if (best_score) *best_score = score[first];
  *kx = first % side - reach;
  *ky = first / side - reach;
  if (second < 0) return "";
  const int dx = std::abs(second % side - reach - *kx), dy = std::abs(second / side - reach - *ky);
  // a shift by one pitch moves a row or column of cells out of the outline: twice its points
  const double cost = 2.0 * inside[first] * (double(dx) / shape.cols + double(dy) / shape.rows);
  if (score[first] - score[second] >= options.min_outline_contrast * cost) return "";
  return Format(
      "the outline does not fix the hole grid: a shift by one pitch scores %.0f %% of "
      "the best",
      100.0 * score[second] / std::max(1, score[first]));
}

}  // namespace

GridPlacement PlaceGrid(const std::vector<DepthPoint>& points, const Eigen::Isometry3d& X_CT,
                        const TrayShape& shape, double max_offset, double max_yaw, double bin,
                        const TrayLocalisationOptions& options) {
  GridPlacement out;
  std::vector<Flat> on, below, above;
  Classify(points, X_CT, options.inlier_sigmas, &on, &below, &above);
  // only where the true grid must be whatever the offset: no margin or table in the histograms
  const Eigen::Vector2d grid(0.5 * shape.cols * shape.pitch, 0.5 * shape.rows * shape.pitch);
  const Eigen::Vector2d window = (grid.array() - max_offset).max(0.5 * shape.pitch);
  const PhaseSearch search(shape, bin, window);
  // the points below and above that the phase search can see, whatever the yaw
  auto in_window = [&](const std::vector<Flat>& points) {
    std::vector<Flat> kept;
    for (const Flat& p : points) {
      if (std::max(std::abs(p.x) - window.x(), std::abs(p.y) - window.y()) <
          window.norm() * max_yaw) {
        kept.push_back(p);
      }
    }
    return kept;
  };
  const std::vector<Flat> below_in_window = in_window(below), above_in_window = in_window(above);

  // yaw in steps that blur the folded window's corners by half a bin at most
  const double yaw_step = 0.5 * search.bin() / window.norm();
  const int steps = static_cast<int>(std::ceil(max_yaw / yaw_step));
  std::vector<double> scores;
  int best = 0;
  for (int i = -steps; i <= steps; ++i) {
    Eigen::Vector2d phase;
    scores.push_back(search.Best(on, below_in_window, above_in_window, i * yaw_step, &phase));
    if (scores.back() > scores[best]) best = static_cast<int>(scores.size()) - 1;
  }
  const int last = static_cast<int>(scores.size()) - 1;
  const double yaw_offset =
      best > 0 && best < last
          ? PhaseSearch::Vertex(scores[best - 1], scores[best], scores[best + 1])
          : 0.0;
  const double yaw = (best - steps + yaw_offset) * yaw_step;
  Eigen::Vector2d phase;
  search.Best(on, below_in_window, above_in_window, yaw, &phase);
  // the grid's offset within one pitch: the hole centre nearest the frame's
  for (int a = 0; a < 2; ++a) phase[a] -= shape.pitch * std::round(phase[a] / shape.pitch);

  // the hole pattern alone cannot tell a phase from one half a pitch over where what stands in
  // the holes reads near the face's height (a window matcher draws a small part into the tray
  // around it): the outline, which holds whole rows and columns of the face, chooses (with no
  // outline the calibration is trusted to half a pitch, and the phase found stands)
  int kx = 0, ky = 0, best_outline = std::numeric_limits<int>::min();
  const Eigen::Vector2d found = phase;
  for (int h = 0; h < (shape.outline_known ? 4 : 1); ++h) {
    Eigen::Vector2d shifted = found + 0.5 * shape.pitch * Eigen::Vector2d(h % 2, h / 2);
    for (int a = 0; a < 2; ++a) shifted[a] -= shape.pitch * std::round(shifted[a] / shape.pitch);
    int x = 0, y = 0, score = 0;
    const std::string reason = FixPitchMultiple(on, below, shape, yaw, shifted, max_offset,
                                                2 * search.bin(), options, &x, &y, &score);
    if (h == 0 || score > best_outline) {
      best_outline = score;
      phase = shifted;
      kx = x;
      ky = y;
      out.reason = reason;
    }
  }
  if (!out.reason.empty()) return out;
  out.ok = true;
  const Eigen::Vector3d move(phase.x() + kx * shape.pitch, phase.y() + ky * shape.pitch, 0);
  out.X_CT = X_CT * Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::Translation3d(move);
  // the phase is good to a bin, the yaw to half a step; but what stands in the holes at the
  // face's height (the parts' sides, seen through the near side of each hole) pushes the circle
  // away from the camera, by up to half the hole's radius
  out.uncertainty = search.bin() + 0.5 * shape.radius + 0.5 * yaw_step * shape.HalfDiagonal();
  return out;
}

}  // namespace traytwin::perception::tray_internal

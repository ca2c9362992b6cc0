#include "sim/tray_mesh.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <tuple>

#include "common/errors.h"
#include "sim/layout.h"

namespace traytwin::sim {
namespace {

constexpr double kTwoPi = 6.283185307179586476925286766559;

// Adds vertices, merging those that coincide (to 1 nm) so shared edges have no cracks.
class MeshWriter {
 public:
  explicit MeshWriter(TriangleMesh* mesh) : mesh_(mesh) {}

  int Vertex(const Eigen::Vector3d& p) {
    const auto key = std::make_tuple(std::llround(p.x() * 1e9), std::llround(p.y() * 1e9),
                                     std::llround(p.z() * 1e9));
    const auto it = index_.find(key);
    if (it != index_.end()) return it->second;
    const int id = static_cast<int>(mesh_->vertices.size());
    mesh_->vertices.push_back(p);
    index_.emplace(key, id);
    return id;
  }
  // A new vertex that is never merged (a different surface through the same point).
  int Own(const Eigen::Vector3d& p) {
    mesh_->vertices.push_back(p);
    return static_cast<int>(mesh_->vertices.size()) - 1;
  }
  void Triangle(int a, int b, int c) { mesh_->faces.push_back({a, b, c}); }
  void Quad(int a, int b, int c, int d) {  // counter-clockwise a b c d
    Triangle(a, b, c);
    Triangle(a, c, d);
  }
  // Starts a new surface: later vertices never merge with earlier ones.
  void NewSurface() { index_.clear(); }

 private:
  TriangleMesh* mesh_;
  std::map<std::tuple<long long, long long, long long>, int> index_;
};

// The top surface of every cell: the ring between the hole circle and the cell square. Gives
// the positions of the grid boundary's vertices along its top (+y) and side (-x) edges.
void AddCellTops(const TrayConfig& tray, int segments, MeshWriter* writer,
                 std::vector<double>* xs_top_out, std::vector<double>* ys_side_out) {
  MeshWriter& w = *writer;
  std::vector<double>& xs_top = *xs_top_out;
  std::vector<double>& ys_side = *ys_side_out;
  const double R = tray.hole_diameter / 2, h = tray.pitch / 2;
  for (int r = 0; r < tray.rows; ++r) {
    for (int c = 0; c < tray.cols; ++c) {
      const Eigen::Vector3d o = HoleCentreInTray(tray, r, c);
      std::vector<int> ring(segments), square(segments);
      for (int i = 0; i < segments; ++i) {
        const double a = kTwoPi * i / segments;
        const double ca = std::cos(a), sa = std::sin(a);
        const double s = h / std::max(std::fabs(ca), std::fabs(sa));
        // snap to the square's edges so that neighbours share vertices exactly
        double sx = s * ca, sy = s * sa;
        if (std::fabs(std::fabs(sx) - h) < 1e-12) sx = std::copysign(h, sx);
        if (std::fabs(std::fabs(sy) - h) < 1e-12) sy = std::copysign(h, sy);
        ring[i] = w.Vertex(o + Eigen::Vector3d(R * ca, R * sa, 0));
        square[i] = w.Vertex(o + Eigen::Vector3d(sx, sy, 0));
        if (r == 0 && sy == h) xs_top.push_back(o.x() + sx);
        if (c == 0 && sx == -h) ys_side.push_back(o.y() + sy);
      }
      for (int i = 0; i < segments; ++i) {
        const int j = (i + 1) % segments;
        w.Quad(ring[i], square[i], square[j], ring[j]);
      }
    }
  }
}

// The margin around the grid, sharing the grid boundary's vertices (`xs_top`, `ys_side`).
void AddMargin(const TrayConfig& tray, std::vector<double> xs_top, std::vector<double> ys_side,
               MeshWriter* writer) {
  MeshWriter& w = *writer;
  const Eigen::Vector2d half = TrayHalfExtents(tray);
  const double gx = half.x() - tray.margin, gy = half.y() - tray.margin;  // grid edge
  if (tray.margin > 0) {
    std::sort(xs_top.begin(), xs_top.end());
    xs_top.erase(std::unique(xs_top.begin(), xs_top.end(),
                             [](double a, double b) { return std::fabs(a - b) < 1e-12; }),
                 xs_top.end());
    std::sort(ys_side.begin(), ys_side.end());
    ys_side.erase(std::unique(ys_side.begin(), ys_side.end(),
                              [](double a, double b) { return std::fabs(a - b) < 1e-12; }),
                  ys_side.end());
    auto P = [](double x, double y) { return Eigen::Vector3d(x, y, 0); };
    for (size_t i = 0; i + 1 < xs_top.size(); ++i) {
      const double x0 = xs_top[i], x1 = xs_top[i + 1];
      w.Quad(w.Vertex(P(x0, gy)), w.Vertex(P(x1, gy)), w.Vertex(P(x1, half.y())),
             w.Vertex(P(x0, half.y())));  // +y strip
      w.Quad(w.Vertex(P(x1, -gy)), w.Vertex(P(x0, -gy)), w.Vertex(P(x0, -half.y())),
             w.Vertex(P(x1, -half.y())));  // -y strip
    }
    for (size_t i = 0; i + 1 < ys_side.size(); ++i) {
      const double y0 = ys_side[i], y1 = ys_side[i + 1];
      w.Quad(w.Vertex(P(-gx, y0)), w.Vertex(P(-gx, y1)), w.Vertex(P(-half.x(), y1)),
             w.Vertex(P(-half.x(), y0)));  // -x strip
      w.Quad(w.Vertex(P(gx, y1)), w.Vertex(P(gx, y0)), w.Vertex(P(half.x(), y0)),
             w.Vertex(P(half.x(), y1)));  // +x strip
    }
    for (double sx : {-1.0, 1.0}) {
      for (double sy : {-1.0, 1.0}) {
        const int a = w.Vertex(P(sx * gx, sy * gy)), b = w.Vertex(P(sx * half.x(), sy * gy));
        const int c = w.Vertex(P(sx * half.x(), sy * half.y())),
                  d = w.Vertex(P(sx * gx, sy * half.y()));
        if (sx * sy > 0)
          w.Quad(a, b, c, d);
        else
          w.Quad(a, d, c, b);
      }
    }
  }
}

// The hole walls (facing the axis) and floors (facing up), each its own smooth surface.
void AddHoles(const TrayConfig& tray, int segments, MeshWriter* writer) {
  MeshWriter& w = *writer;
  const double R = tray.hole_diameter / 2, D = tray.hole_depth;
  for (int r = 0; r < tray.rows; ++r) {
    for (int c = 0; c < tray.cols; ++c) {
      const Eigen::Vector3d o = HoleCentreInTray(tray, r, c);
      w.NewSurface();
      std::vector<int> top(segments), bottom(segments), floor(segments);
      for (int i = 0; i < segments; ++i) {
        const double a = kTwoPi * i / segments;
        const Eigen::Vector3d rim = o + Eigen::Vector3d(R * std::cos(a), R * std::sin(a), 0);
        top[i] = w.Own(rim);
        bottom[i] = w.Own(rim - Eigen::Vector3d(0, 0, D));
      }
      for (int i = 0; i < segments; ++i) {
        const int j = (i + 1) % segments;
        w.Quad(top[i], top[j], bottom[j], bottom[i]);
      }
      const int centre = w.Own(o - Eigen::Vector3d(0, 0, D));
      for (int i = 0; i < segments; ++i) {
        const double a = kTwoPi * i / segments;
        floor[i] = w.Own(o + Eigen::Vector3d(R * std::cos(a), R * std::sin(a), -D));
      }
      for (int i = 0; i < segments; ++i) w.Triangle(centre, floor[i], floor[(i + 1) % segments]);
    }
  }
}

// The sides and bottom of the block.
void AddBlock(const TrayConfig& tray, MeshWriter* writer) {
  MeshWriter& w = *writer;
  const Eigen::Vector2d half = TrayHalfExtents(tray);
  w.NewSurface();
  const double T = tray.thickness;
  const double X = half.x(), Y = half.y();
  auto V = [&w](double x, double y, double z) { return w.Own(Eigen::Vector3d(x, y, z)); };
  w.Quad(V(-X, -Y, -T), V(X, -Y, -T), V(X, -Y, 0), V(-X, -Y, 0));  // -y side
  w.Quad(V(X, Y, -T), V(-X, Y, -T), V(-X, Y, 0), V(X, Y, 0));      // +y side
  w.Quad(V(-X, Y, -T), V(-X, -Y, -T), V(-X, -Y, 0), V(-X, Y, 0));  // -x side
  w.Quad(V(X, -Y, -T), V(X, Y, -T), V(X, Y, 0), V(X, -Y, 0));      // +x side
  w.Quad(V(-X, -Y, -T), V(-X, Y, -T), V(X, Y, -T), V(X, -Y, -T));  // bottom
}

}  // namespace

Eigen::Vector2d TrayHalfExtents(const TrayConfig& tray) {
  return {0.5 * tray.cols * tray.pitch + tray.margin, 0.5 * tray.rows * tray.pitch + tray.margin};
}

TriangleMesh BuildTrayMesh(const TrayConfig& tray, int segments) {
  TT_DEMAND(segments >= 8 && segments % 8 == 0);
  TriangleMesh mesh;
  MeshWriter w(&mesh);
  std::vector<double> xs_top, ys_side;  // grid-boundary vertex positions for the margin
  AddCellTops(tray, segments, &w, &xs_top, &ys_side);
  AddMargin(tray, std::move(xs_top), std::move(ys_side), &w);
  AddHoles(tray, segments, &w);
  AddBlock(tray, &w);
  return mesh;
}

}  // namespace traytwin::sim

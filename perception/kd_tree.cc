#include "perception/kd_tree.h"

#include <algorithm>

namespace traytwin::perception {
namespace {
constexpr int kLeafSize = 8;
}

KdTree3::KdTree3(const std::vector<Eigen::Vector3d>& points)
    : points_(points), order_(points.size()) {
  for (size_t i = 0; i < order_.size(); ++i) order_[i] = static_cast<int>(i);
  nodes_.reserve(2 * points.size() / kLeafSize + 2);
  if (!points_.empty()) Build(0, static_cast<int>(points_.size()));
}

int KdTree3::Build(int begin, int end) {
  const int id = static_cast<int>(nodes_.size());
  nodes_.emplace_back();
  Node node;
  node.begin = begin;
  node.end = end;
  if (end - begin > kLeafSize) {
    Eigen::Vector3d lo = points_[order_[begin]], hi = lo;
    for (int i = begin; i < end; ++i) {
      lo = lo.cwiseMin(points_[order_[i]]);
      hi = hi.cwiseMax(points_[order_[i]]);
    }
    int axis = 0;
    (hi - lo).maxCoeff(&axis);
    const int mid = (begin + end) / 2;
    std::nth_element(order_.begin() + begin, order_.begin() + mid, order_.begin() + end,
                     [&](int a, int b) { return points_[a][axis] < points_[b][axis]; });
    node.axis = axis;
    node.split = points_[order_[mid]][axis];
    node.left = Build(begin, mid);
    node.right = Build(mid, end);
  }
  nodes_[id] = node;
  return id;
}

int KdTree3::Nearest(const Eigen::Vector3d& q, double* dist2, double max_dist2) const {
  return NearestFrom(-1, q, dist2, max_dist2);
}

int KdTree3::NearestFrom(int hint, const Eigen::Vector3d& q, double* dist2,
                         double max_dist2) const {
  int best = -1;
  double best_d2 = max_dist2;
  if (hint >= 0) {
    const double d2 = (points_[hint] - q).squaredNorm();
    if (d2 < best_d2) {
      best_d2 = d2;
      best = hint;
    }
  }
  if (nodes_.empty()) {
    *dist2 = best_d2;
    return -1;
  }
  // depth-first, nearer child first; a far child is visited only if the split plane is within
  // the best distance so far
  struct Entry {
    int node;
    double plane_d2;
  };
  Entry stack[64];
  int top = 0;
  stack[top++] = {0, 0.0};
  while (top > 0) {
    const Entry e = stack[--top];
    if (e.plane_d2 > best_d2) continue;
    const Node& n = nodes_[e.node];
    if (n.axis < 0) {
      for (int i = n.begin; i < n.end; ++i) {
        const double d2 = (points_[order_[i]] - q).squaredNorm();
        if (d2 < best_d2) {
          best_d2 = d2;
          best = order_[i];
        }
      }
      continue;
    }
    const double diff = q[n.axis] - n.split;
    const int near = diff < 0 ? n.left : n.right;
    const int far = diff < 0 ? n.right : n.left;
    stack[top++] = {far, diff * diff};
    stack[top++] = {near, 0.0};
  }
  *dist2 = best_d2;
  return best;
}

}  // namespace traytwin::perception

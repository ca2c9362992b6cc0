#pragma once
/// A static 3D k-d tree for nearest-neighbour queries (ICP correspondences against a model
/// cloud built once per frame).

#include <Eigen/Core>
#include <limits>
#include <vector>

namespace traytwin::perception {

class KdTree3 {
 public:
  explicit KdTree3(const std::vector<Eigen::Vector3d>& points);

  /// Index of the point nearest `q` no farther than sqrt(max_dist2), or -1; its squared
  /// distance in `*dist2`.
  int Nearest(const Eigen::Vector3d& q, double* dist2,
              double max_dist2 = std::numeric_limits<double>::infinity()) const;
  /// The same, starting from point `hint` (-1: none) as the best so far: a query that moved
  /// a little since it last found `hint` visits only the few nodes nearer than it.
  int NearestFrom(int hint, const Eigen::Vector3d& q, double* dist2,
                  double max_dist2 = std::numeric_limits<double>::infinity()) const;

  size_t size() const { return points_.size(); }

 private:
  struct Node {
    double split = 0;
    int axis = -1;  // -1: leaf holding order_[begin, end)
    int left = -1, right = -1;
    int begin = 0, end = 0;
  };
  int Build(int begin, int end);

  std::vector<Eigen::Vector3d> points_;
  std::vector<int> order_;
  std::vector<Node> nodes_;
};

}  // namespace traytwin::perception

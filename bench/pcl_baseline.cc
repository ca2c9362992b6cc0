#include "bench/pcl_baseline.h"

#include <pcl/ModelCoefficients.h>
#include <pcl/console/print.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/icp.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/sac_segmentation.h>

namespace traytwin::bench {

using Cloud = pcl::PointCloud<pcl::PointXYZ>;

struct PclBaseline::Impl {
  Cloud::Ptr model{new Cloud};
  pcl::search::KdTree<pcl::PointXYZ>::Ptr tree{new pcl::search::KdTree<pcl::PointXYZ>};
};

PclBaseline::PclBaseline(const perception::ModelCloud& model) : impl_(new Impl) {
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);  // RANSAC warns on every bad sample
  for (const auto& p : model.points) impl_->model->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  impl_->tree->setInputCloud(impl_->model);
}

PclBaseline::~PclBaseline() = default;

BaselinePose PclBaseline::Estimate(const std::vector<Eigen::Vector3d>& segment_W,
                                   const Eigen::Vector3d& up_W, const Eigen::Vector3d& camera_W,
                                   const PartDims& part) const {
  BaselinePose out;
  Cloud::Ptr scene(new Cloud);
  for (const auto& p : segment_W) scene->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));

  // the axis line, 4 mm
  pcl::SACSegmentation<pcl::PointXYZ> sac;
  pcl::ModelCoefficients line, plane;
  pcl::PointIndices inliers;
  sac.setModelType(pcl::SACMODEL_LINE);
  sac.setMethodType(pcl::SAC_RANSAC);
  sac.setDistanceThreshold(0.004);
  sac.setMaxIterations(200);
  sac.setInputCloud(scene);
  sac.segment(inliers, line);
  if (line.values.size() < 6) return out;
  Eigen::Vector3d axis(line.values[3], line.values[4], line.values[5]);
  axis.normalize();
  if (axis.dot(up_W) < 0) axis = -axis;
  // the plane parallel to it, 2 mm
  pcl::SACSegmentation<pcl::PointXYZ> sac_plane;
  sac_plane.setModelType(pcl::SACMODEL_PARALLEL_PLANE);
  sac_plane.setMethodType(pcl::SAC_RANSAC);
  sac_plane.setDistanceThreshold(0.002);
  sac_plane.setMaxIterations(200);
  sac_plane.setAxis(axis.cast<float>());
  sac_plane.setEpsAngle(5 * M_PI / 180);
  sac_plane.setInputCloud(scene);
  sac_plane.segment(inliers, plane);
  if (plane.values.size() < 4) return out;
  Eigen::Vector3d normal(plane.values[0], plane.values[1], plane.values[2]);
  normal = (normal - normal.dot(axis) * axis).normalized();
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& p : segment_W) centroid += p;
  centroid /= static_cast<double>(segment_W.size());
  if (normal.dot(camera_W - centroid) < 0) normal = -normal;
  // the same two starts as traytwin: the line's axis, and the tray's normal
  double best_fitness = INFINITY;
  for (const Eigen::Vector3d& start_axis : {axis, up_W}) {
    Eigen::Vector3d a = start_axis, origin = centroid;
    const Eigen::Vector3d n = (normal - normal.dot(a) * a).normalized();
    perception::CentreOnPart(segment_W, up_W, n, part, false, &a, &origin);
    const Eigen::Isometry3d start = perception::PaperFrame(a, n, origin);
    // ICP: the scene onto the model, in the model frame, against the tree built once; PCL's
    // epsilons compare squared translation and mean squared error in the clouds' units (metres)
    pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> icp;
    icp.setInputSource(scene);
    icp.setInputTarget(impl_->model);
    icp.setSearchMethodTarget(impl_->tree, true);
    icp.setMaximumIterations(20);
    icp.setTransformationEpsilon(1e-12);   // (1e-6 mm)^2 of the paper, in m^2
    icp.setEuclideanFitnessEpsilon(1e-7);  // 0.1 mm^2
    icp.setMaxCorrespondenceDistance(0.002);
    Cloud aligned;
    icp.align(aligned, start.inverse().matrix().cast<float>());
    if (!icp.hasConverged()) continue;
    const double fitness = icp.getFitnessScore(0.002);
    if (fitness >= best_fitness) continue;
    best_fitness = fitness;
    Eigen::Isometry3d X_PW;
    X_PW.matrix() = icp.getFinalTransformation().cast<double>();
    out.start = start;
    out.X_WP = X_PW.inverse();
  }
  if (!std::isfinite(best_fitness)) return out;
  // the symmetric model may come out upside down
  if (out.X_WP.linear().col(2).dot(up_W) < 0) {
    out.X_WP.linear() =
        out.X_WP.linear() * Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  }
  out.ok = out.X_WP.matrix().allFinite();
  return out;
}

}  // namespace traytwin::bench

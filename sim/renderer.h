#pragma once
/// Offscreen rendering of a MuJoCo model from one of its cameras: colour, metric depth and
/// instance masks. Needs a current OpenGL context (GlContext). The image size is the model's
/// offscreen buffer size (visual/global offwidth, offheight).

#include <mujoco/mujoco.h>

#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

namespace traytwin::sim {

class Renderer {
 public:
  /// Geom groups drawn (MuJoCo's viewer defaults: 0, 1 and 2).
  explicit Renderer(const mjModel* m);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  int width() const { return width_; }
  int height() const { return height_; }

  /// Colour image, CV_8UC3 in RGB order, top row first.
  cv::Mat RenderRgb(mjData* d, int camera);
  /// The same from a free camera (mjCAMERA_FREE: lookat, distance, azimuth, elevation).
  cv::Mat RenderRgb(mjData* d, const mjvCamera& camera);

  /// Planar depth (metres along the optical axis, CV_32FC1, 0 where nothing was hit) and,
  /// per pixel, the instance id of the geom seen there (CV_16UC1): geom_instance[geom id],
  /// 0 for geoms that are no instance. One segmentation pass gives both.
  void RenderDepthAndInstances(mjData* d, int camera, const std::vector<uint16_t>& geom_instance,
                               cv::Mat* depth, cv::Mat* instances);

  /// How many pixels each instance (1..n) would cover with nothing else in the scene. Instances
  /// are drawn a group at a time (`instance_group[id]`, 0-based; index 0 unused), so instances
  /// of one group must not overlap each other in the image. `group_instances` (optional)
  /// receives each group's image of instance ids (CV_16UC1, top row first): every instance's
  /// whole silhouette, as if nothing hid it.
  std::vector<int> IsolatedPixelCounts(mjData* d, int camera,
                                       const std::vector<uint16_t>& geom_instance,
                                       const std::vector<int>& instance_group,
                                       std::vector<cv::Mat>* group_instances = nullptr);

  /// Converts MuJoCo's window depth (0..1) to metres for this model; 0 for the far plane.
  float WindowToMetric(float window_depth) const;

 private:
  void Update(mjData* d, int camera);
  cv::Mat ReadRgb();
  void RenderSegmentation(std::vector<unsigned char>* rgb, std::vector<float>* depth);
  // instance id of each segmentation colour id (segid + 1) of the current scene
  std::vector<uint16_t> InstanceBySegmentColour(const std::vector<uint16_t>& geom_instance) const;

  const mjModel* m_;
  int width_ = 0, height_ = 0;
  double znear_ = 0, zfar_ = 0;
  mjvScene scene_;
  mjvOption option_;
  mjvCamera camera_;
  mjrContext context_;
  std::vector<unsigned char> rgb_buffer_;
  std::vector<float> depth_buffer_;
};

}  // namespace traytwin::sim

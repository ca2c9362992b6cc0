#include "sim/renderer.h"

#include <algorithm>
#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>
#include <stdexcept>

#include "sim/mujoco_runtime.h"

namespace traytwin::sim {
namespace {

// Copies a bottom-up buffer into a top-down image.
void FlipInto(const unsigned char* src, int width, int height, cv::Mat* dst) {
  dst->create(height, width, CV_8UC3);
  for (int r = 0; r < height; ++r) {
    std::copy_n(src + static_cast<size_t>(height - 1 - r) * width * 3, width * 3, dst->ptr(r));
  }
}

}  // namespace

Renderer::Renderer(const mjModel* m) : m_(m) {
  InstallMujocoHandlers();
  width_ = m->vis.global.offwidth;
  height_ = m->vis.global.offheight;
  znear_ = m->vis.map.znear * m->stat.extent;
  zfar_ = m->vis.map.zfar * m->stat.extent;
  mjv_defaultScene(&scene_);
  mjv_defaultOption(&option_);
  mjv_defaultCamera(&camera_);
  mjr_defaultContext(&context_);
  mjv_makeScene(m, &scene_, m->ngeom + 200);
  mjr_makeContext(m, &context_, mjFONTSCALE_50);
  mjr_setBuffer(mjFB_OFFSCREEN, &context_);
  if (context_.currentBuffer != mjFB_OFFSCREEN || context_.offWidth != width_ ||
      context_.offHeight != height_) {
    mjr_freeContext(&context_);
    mjv_freeScene(&scene_);
    throw std::runtime_error("the OpenGL context gives no offscreen buffer of " +
                             std::to_string(width_) + "x" + std::to_string(height_));
  }
  rgb_buffer_.resize(static_cast<size_t>(3) * width_ * height_);
  depth_buffer_.resize(static_cast<size_t>(width_) * height_);
}

Renderer::~Renderer() {
  mjr_freeContext(&context_);
  mjv_freeScene(&scene_);
}

float Renderer::WindowToMetric(float window_depth) const {
  if (window_depth >= 1.0f) return 0.0f;
  return static_cast<float>(znear_ * zfar_ / (zfar_ - window_depth * (zfar_ - znear_)));
}

void Renderer::Update(mjData* d, int camera) {
  camera_.type = mjCAMERA_FIXED;
  camera_.fixedcamid = camera;
  mjv_updateScene(m_, d, &option_, nullptr, &camera_, mjCAT_ALL, &scene_);
}

cv::Mat Renderer::RenderRgb(mjData* d, int camera) {
  Update(d, camera);
  return ReadRgb();
}

cv::Mat Renderer::RenderRgb(mjData* d, const mjvCamera& camera) {
  camera_ = camera;
  mjv_updateScene(m_, d, &option_, nullptr, &camera_, mjCAT_ALL, &scene_);
  return ReadRgb();
}

cv::Mat Renderer::ReadRgb() {
  const mjrRect viewport = {0, 0, width_, height_};
  mjr_render(viewport, &scene_, &context_);
  mjr_readPixels(rgb_buffer_.data(), nullptr, viewport, &context_);
  cv::Mat rgb;
  FlipInto(rgb_buffer_.data(), width_, height_, &rgb);
  return rgb;
}

void Renderer::RenderSegmentation(std::vector<unsigned char>* rgb, std::vector<float>* depth) {
  const mjrRect viewport = {0, 0, width_, height_};
  scene_.flags[mjRND_SEGMENT] = 1;
  scene_.flags[mjRND_IDCOLOR] = 1;
  mjr_render(viewport, &scene_, &context_);
  scene_.flags[mjRND_SEGMENT] = 0;
  scene_.flags[mjRND_IDCOLOR] = 0;
  mjr_readPixels(rgb->data(), depth ? depth->data() : nullptr, viewport, &context_);
}

void Renderer::RenderDepthAndInstances(mjData* d, int camera,
                                       const std::vector<uint16_t>& geom_instance, cv::Mat* depth,
                                       cv::Mat* instances) {
  Update(d, camera);
  RenderSegmentation(&rgb_buffer_, &depth_buffer_);
  const std::vector<uint16_t> by_colour = InstanceBySegmentColour(geom_instance);
  depth->create(height_, width_, CV_32FC1);
  instances->create(height_, width_, CV_16UC1);
  const float n = static_cast<float>(znear_), f = static_cast<float>(zfar_);
  cv::parallel_for_(cv::Range(0, height_), [&](const cv::Range& rows) {
    for (int r = rows.start; r < rows.end; ++r) {
      const size_t src_row = static_cast<size_t>(height_ - 1 - r) * width_;
      const float* window = &depth_buffer_[src_row];
      const unsigned char* colour = &rgb_buffer_[3 * src_row];
      float* drow = depth->ptr<float>(r);
      uint16_t* irow = instances->ptr<uint16_t>(r);
      for (int c = 0; c < width_; ++c) {
        const float w = window[c];
        drow[c] = w >= 1.0f ? 0.0f : n * f / (f - w * (f - n));
        const unsigned id = colour[3 * c] | (colour[3 * c + 1] << 8) | (colour[3 * c + 2] << 16);
        irow[c] = id < by_colour.size() ? by_colour[id] : 0;
      }
    }
  });
}

std::vector<uint16_t> Renderer::InstanceBySegmentColour(
    const std::vector<uint16_t>& geom_instance) const {
  // colour id = segid + 1, segid the geom's index in the scene
  std::vector<uint16_t> table(scene_.ngeom + 1, 0);
  for (int i = 0; i < scene_.ngeom; ++i) {
    const mjvGeom& g = scene_.geoms[i];
    if (g.objtype == mjOBJ_GEOM && g.objid >= 0 &&
        g.objid < static_cast<int>(geom_instance.size())) {
      table[g.segid + 1] = geom_instance[g.objid];
    }
  }
  return table;
}

std::vector<int> Renderer::IsolatedPixelCounts(mjData* d, int camera,
                                               const std::vector<uint16_t>& geom_instance,
                                               const std::vector<int>& instance_group,
                                               std::vector<cv::Mat>* group_instances) {
  std::vector<int> counts(instance_group.size(), 0);
  if (group_instances) group_instances->clear();
  const int groups = instance_group.size() > 1
                         ? *std::max_element(instance_group.begin() + 1, instance_group.end()) + 1
                         : 0;
  for (int group = 0; group < groups; ++group) {
    Update(d, camera);
    // keep only the geoms of this group's instances
    int kept = 0;
    for (int i = 0; i < scene_.ngeom; ++i) {
      const mjvGeom& g = scene_.geoms[i];
      if (g.objtype != mjOBJ_GEOM || g.objid < 0 ||
          g.objid >= static_cast<int>(geom_instance.size())) {
        continue;
      }
      const uint16_t instance = geom_instance[g.objid];
      if (instance == 0 || instance_group[instance] != group) continue;
      scene_.geoms[kept] = g;
      scene_.geoms[kept].segid = kept;  // the colour a geom is drawn in
      ++kept;
    }
    scene_.ngeom = kept;
    RenderSegmentation(&rgb_buffer_, nullptr);
    const std::vector<uint16_t> by_colour = InstanceBySegmentColour(geom_instance);
    for (size_t p = 0; p < depth_buffer_.size(); ++p) {
      const unsigned char* px = &rgb_buffer_[3 * p];
      const unsigned id = px[0] | (px[1] << 8) | (px[2] << 16);
      if (id < by_colour.size() && by_colour[id]) ++counts[by_colour[id]];
    }
    if (group_instances) {
      cv::Mat ids(height_, width_, CV_16UC1);
      for (int r = 0; r < height_; ++r) {
        const unsigned char* colour =
            &rgb_buffer_[3 * static_cast<size_t>(height_ - 1 - r) * width_];
        uint16_t* row = ids.ptr<uint16_t>(r);
        for (int c = 0; c < width_; ++c) {
          const unsigned id = colour[3 * c] | (colour[3 * c + 1] << 8) | (colour[3 * c + 2] << 16);
          row[c] = id < by_colour.size() ? by_colour[id] : 0;
        }
      }
      group_instances->push_back(ids);
    }
  }
  return counts;
}

}  // namespace traytwin::sim

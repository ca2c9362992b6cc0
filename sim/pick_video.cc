#include "sim/pick_video.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "common/errors.h"
#include "common/output_file.h"
#include "io/frame_io.h"
#include "perception/frame.h"
#include "sim/mujoco_runtime.h"
#include "sim/renderer.h"

namespace traytwin::sim {

namespace fs = std::filesystem;

PickVideo WritePickVideo(const Cell& cell, const PickRecording& recording, double tool_yaw,
                         const std::string& stem, const std::string& caption) {
  PickVideo video;
  const ModelPtr model = LoadModelFromXml(RecordingMjcf(cell, recording));
  // the cell's near plane is the RGB-D camera's (tens of centimetres); this camera stands 14 cm
  // from the jaws (MuJoCo's near plane is a fraction of the model's extent)
  model->vis.map.znear = static_cast<float>(0.01 / model->stat.extent);
  const DataPtr data = MakeData(model.get());
  Renderer renderer(model.get());

  // across the jaws, a little from above, at the part's start
  mjvCamera camera;
  mjv_defaultCamera(&camera);
  camera.type = mjCAMERA_FREE;
  const Eigen::Vector3d target =
      recording.layout.parts.empty()
          ? cell.layout().X_WT.translation()
          : Eigen::Vector3d(recording.layout.parts.front().X_WP.translation());
  for (int i = 0; i < 3; ++i) camera.lookat[i] = target[i];
  camera.lookat[2] += 0.01;
  camera.distance = 0.14;
  camera.azimuth = (tool_yaw + M_PI / 2) * 180 / M_PI;
  camera.elevation = -25;

  const int width = renderer.width() / 2, height = renderer.height() / 2;
  const double fps = 0.5 / recording.frame_interval;  // half speed
  fs::create_directories(fs::path(stem).parent_path());
  cv::VideoWriter writer;
  const std::string mp4 = stem + ".mp4";
  // the encoder writes a file of its own beside the video, moved into place when whole
  const std::string encoding =
      (fs::path(stem).parent_path() / ("." + fs::path(stem).filename().string() + ".encoding.mp4"))
          .string();
  writer.open(encoding, cv::VideoWriter::fourcc('m', 'p', '4', 'v'), fps, cv::Size(width, height));
  video.mp4 = writer.isOpened();
  video.path = video.mp4 ? mp4 : stem;
  if (!video.mp4) fs::create_directories(stem);

  for (size_t f = 0; f < recording.qpos.size(); ++f) {
    std::copy(recording.qpos[f].begin(), recording.qpos[f].end(), data->qpos);
    mj_forward(model.get(), data.get());
    const cv::Mat rgb = renderer.RenderRgb(data.get(), camera);
    cv::Mat small, bgr;
    cv::resize(rgb, small, cv::Size(width, height), 0, 0, cv::INTER_AREA);
    cv::cvtColor(small, bgr, cv::COLOR_RGB2BGR);
    char stamp[64];
    std::snprintf(stamp, sizeof stamp, "t = %.3f s (half speed)", f * recording.frame_interval);
    cv::putText(bgr, caption, {10, 22}, cv::FONT_HERSHEY_SIMPLEX, 0.5, {255, 255, 255}, 1,
                cv::LINE_AA);
    cv::putText(bgr, stamp, {10, height - 12}, cv::FONT_HERSHEY_SIMPLEX, 0.5, {255, 255, 255}, 1,
                cv::LINE_AA);
    if (video.mp4) {
      writer.write(bgr);
    } else {
      char name[32];
      std::snprintf(name, sizeof name, "frame_%04zu.png", f);
      io::WriteImageFile((fs::path(stem) / name).string(), bgr);
    }
    ++video.frames;
  }
  if (video.mp4) {
    writer.release();
    // VideoWriter reports no failure of its own: a video that is not there, or empty, is one
    std::error_code ec;
    const auto size = fs::file_size(encoding, ec);
    if (ec || size == 0) {
      fs::remove(encoding, ec);
      throw IoError(
          mp4, "the video encoder wrote nothing (a full disk, or no permission to write there?)");
    }
    std::ifstream in(encoding, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const bool read = in.good() || in.eof();
    fs::remove(encoding, ec);
    if (!read || bytes.size() != size)
      throw IoError(mp4, "cannot read back the encoded video from " + encoding);
    WriteOutputFile(mp4, bytes);
  }
  return video;
}

}  // namespace traytwin::sim

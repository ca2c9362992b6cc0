#include "sim/pick_video.h"

#include <fcntl.h>
#include <unistd.h>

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

namespace {

// OpenCV's FFmpeg writer says on stderr that the WebM format has no tag for VP8, then writes
// VP8 all the same: that line is kept off stderr (an encoder that does not open is told apart
// by isOpened, and the frames go to PNG files instead)
void OpenVp8Quietly(cv::VideoWriter* writer, const std::string& path, double fps, cv::Size size) {
  std::fflush(stderr);
  const int saved = dup(STDERR_FILENO);
  const int null = open("/dev/null", O_WRONLY | O_CLOEXEC);
  if (saved >= 0 && null >= 0) dup2(null, STDERR_FILENO);
  writer->open(path, cv::VideoWriter::fourcc('V', 'P', '8', '0'), fps, size);
  if (saved >= 0) {
    dup2(saved, STDERR_FILENO);
    close(saved);
  }
  if (null >= 0) close(null);
}

}  // namespace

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
  const std::string webm = stem + ".webm";
  // the encoder writes a file of its own beside the video, moved into place when whole
  const std::string encoding =
      (fs::path(stem).parent_path() / ("." + fs::path(stem).filename().string() + ".encoding.webm"))
          .string();
  OpenVp8Quietly(&writer, encoding, fps, cv::Size(width, height));
  video.webm = writer.isOpened();
  video.path = video.webm ? webm : stem;
  if (!video.webm) fs::create_directories(stem);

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
    if (video.webm) {
      writer.write(bgr);
    } else {
      char name[32];
      std::snprintf(name, sizeof name, "frame_%04zu.png", f);
      io::WriteImageFile((fs::path(stem) / name).string(), bgr);
    }
    ++video.frames;
  }
  if (video.webm) {
    writer.release();
    // VideoWriter reports no failure of its own: a video that is not there, or empty, is one
    std::error_code ec;
    const auto size = fs::file_size(encoding, ec);
    if (ec || size == 0) {
      fs::remove(encoding, ec);
      throw IoError(
          webm, "the video encoder wrote nothing (a full disk, or no permission to write there?)");
    }
    std::ifstream in(encoding, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const bool read = in.good() || in.eof();
    fs::remove(encoding, ec);
    if (!read || bytes.size() != size)
      throw IoError(webm, "cannot read back the encoded video from " + encoding);
    WriteOutputFile(webm, bytes);
  }
  return video;
}

}  // namespace traytwin::sim

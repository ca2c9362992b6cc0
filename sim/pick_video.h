#pragma once
/// Videos of recorded picks, from a side camera that looks across the jaws, so an engineer can
/// see why a pick failed. Needs a current OpenGL context (GlContext).

#include <string>

#include "sim/cell.h"
#include "sim/pick.h"

namespace traytwin::sim {

struct PickVideo {
  std::string path;  ///< the .webm file, or the folder of PNG frames
  bool webm = false;
  int frames = 0;
};

/// Writes `stem`.webm (VP8 in WebM through OpenCV's VideoWriter and FFmpeg's libvpx, which web
/// browsers play) at half speed, or, where no encoder opens, the folder `stem`/ with one PNG per
/// frame. `tool_yaw` is the closing direction: the
/// camera looks along the pad faces. `caption` is drawn on every frame.
PickVideo WritePickVideo(const Cell& cell, const PickRecording& recording, double tool_yaw,
                         const std::string& stem, const std::string& caption);

}  // namespace traytwin::sim

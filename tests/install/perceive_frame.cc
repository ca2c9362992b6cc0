// A cell program of its own, as a user of the installed package writes it: reads a frame
// directory (camera.json, rgb.png, depth.png, tray.json), finds the parts with the classical
// detector and prints, per hole, what perception concluded.
//
//   perceive_frame FRAME_DIR DIAMETER_MM LENGTH_MM
//
// Exit status 0 when the frame was perceived, 1 when it could not be read.

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <map>
#include <string>

#include "io/frame_io.h"
#include "io/tray_prior_io.h"
#include "perception/pipeline.h"

int main(int argc, char** argv) {
  using namespace traytwin;
  if (argc != 4) {
    std::fprintf(stderr, "usage: perceive_frame FRAME_DIR DIAMETER_MM LENGTH_MM\n");
    return 2;
  }
  const std::string dir = argv[1];
  try {
    const perception::Frame frame = io::ReadFrame(dir);
    const perception::TrayPrior tray = io::ReadTrayPrior(dir + "/tray.json");
    perception::PartModel part;
    part.shape.radius = 0.5e-3 * std::atof(argv[2]);
    part.shape.length = 1e-3 * std::atof(argv[3]);
    const perception::PerceptionOptions options;  // the paper's values; the sensor a D415
    const perception::Pipeline pipeline(options, part, GripperShape{});
    const auto detector = perception::MakeDetector(options.detector, part.shape, tray, nullptr, 1);
    const perception::FrameResult result = pipeline.Run(frame, tray, *detector);
    std::map<std::string, int> by_status;
    for (const perception::PartResult& r : result.parts) {
      ++by_status[perception::StatusName(r.status)];
      if (r.status == perception::PartStatus::kOk) {
        const Eigen::Vector3d g = r.grasp.p_W * 1e3;
        std::printf("hole %d %d ok grasp_mm %.2f %.2f %.2f\n", r.hole[0], r.hole[1], g.x(), g.y(),
                    g.z());
      }
    }
    for (const auto& [status, n] : by_status) std::printf("%s %d\n", status.c_str(), n);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "perceive_frame: %s\n", e.what());
    return 1;
  }
  return 0;
}

#pragma once
/// A part as its bounding cylinder: what the tray's holes, the pads and perception's fits need
/// of it, whatever its mesh. One type for the simulator, perception and their tests.

namespace traytwin {

struct PartDims {
  /// Defaults: the default scene's part, 10 mm across and 30 mm long (sim/scene.h takes its
  /// defaults from here).
  double radius = 0.005;  ///< of the bounding cylinder
  double length = 0.030;  ///< along the central axis
};

}  // namespace traytwin

# Camera placement: distance from the tray's centre against the camera's tilt from vertical,
# 10 trays a cell. Perception sees the parts from farther and more obliquely; the picks say
# what that costs.
#   traytwin sweep scenes/sweeps/camera_height_angle.yaml --out out/sweeps/camera --jobs 2
base: ../default.yaml
configs_per_cell: 10
scorer: geometric
grid:
  camera.distance_mm: [700, 850, 1000, 1200]
  camera.tilt_deg: [0, 15, 30]

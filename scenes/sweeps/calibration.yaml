# How good must the hand-eye and tray calibration be? The camera pose and the hole array that
# perception is given are off the truth by a set distance, 10 trays a cell.
#   traytwin sweep scenes/sweeps/calibration.yaml --out out/sweeps/calibration --jobs 2
base: ../default.yaml
configs_per_cell: 10
scorer: geometric
grid:
  calibration.camera_position_error_mm: [0, 0.5, 1, 2]
  calibration.tray_position_error_mm: [0, 0.5, 1, 2]

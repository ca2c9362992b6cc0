# The d415 model fitted to the stereo model (scenes/fitted_d415.yaml) beside the stereo model
# itself: do the fitted parameters give the stereo model's verdicts? Camera distance 0.5-1.6 m,
# every cell beside its twin with stereo depth on the same trays, 4 trays a cell.
#   traytwin sweep scenes/sweeps/fitted_depth_model.yaml --out out/sweeps/fitted_depth_model --jobs 2
base: ../fitted_d415.yaml
configs_per_cell: 4
scorer: geometric
grid:
  camera.distance_mm: [500, 700, 900, 1000, 1100, 1300, 1500, 1600]
compare: {camera.depth_model: stereo}

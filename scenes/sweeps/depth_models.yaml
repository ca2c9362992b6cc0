# Does the parametric d415 model give the same verdicts as the rendered stereo model it stands
# for? Camera distance 0.5-1.6 m, every cell beside its twin with stereo depth on the same
# trays (compare), 4 trays a cell; the report plots success against distance for both.
#   traytwin sweep scenes/sweeps/depth_models.yaml --out out/sweeps/depth_models --jobs 2
base: ../default.yaml
configs_per_cell: 4
scorer: geometric
grid:
  camera.distance_mm: [500, 700, 900, 1000, 1100, 1300, 1500, 1600]
compare: {camera.depth_model: stereo}

# Which losses come from the depth sensor? Camera distance, each cell beside its twin with ideal
# depth on the same trays, 10 trays a cell.
#   traytwin sweep scenes/sweeps/depth_sensor.yaml --out out/sweeps/depth_sensor --jobs 2
base: ../default.yaml
configs_per_cell: 10
scorer: geometric
grid:
  camera.distance_mm: [700, 1000, 1300]
compare: {camera.depth_model: ideal}

# Hole clearance against tilt: how wide must the holes be, and how far may parts lean, before
# picks fail? 4 hole diameters x 3 tilt ranges, 10 trays each (1,920 parts a cell).
#   traytwin sweep scenes/sweeps/clearance_tilt.yaml --out out/sweeps/clearance_tilt --jobs 2
base: ../default.yaml
configs_per_cell: 10
scorer: geometric
grid:
  tray.hole_diameter_mm: [13, 14, 15, 16]
  tilt.max_deg: [4, 7, 10]

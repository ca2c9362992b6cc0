# a 2 x 2 tray seen by a small camera: a frame whose files are small fuzz seeds
seed: 3
tray:
  rows: 2
  cols: 2
occupancy:
  filled: [[0, 0], [0, 1], [1, 1]]
tilt:
  fraction: 0.5
camera:
  width: 320
  height: 240
  distance_mm: 400

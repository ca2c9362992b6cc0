# A tray being emptied: 40 % of the holes filled at random, the corners always empty, steep
# tilts in wider holes, and the camera lower and more oblique.
seed: 3
tray:
  hole_diameter_mm: 15
occupancy:
  fill_fraction: 0.4
  empty: [[0, 0], [0, 7], [7, 0], [7, 7]]
tilt:
  fraction: 0.6
  min_deg: 6
  max_deg: 16
camera:
  distance_mm: 800
  tilt_deg: 35

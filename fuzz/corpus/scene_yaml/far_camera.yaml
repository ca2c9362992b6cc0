# The default cell with the camera 1.5 m from the tray, the paper's stated working limit: the
# D415's depth noise is 3.5 mm there, a part shows about 37 depth samples, and the thresholds
# perception derives from the cell follow (traytwin perceive writes them into poses.json).
seed: 1

tray:
  rows: 8
  cols: 8
  pitch_mm: 24
  hole_diameter_mm: 14
  hole_depth_mm: 15
  thickness_mm: 22
  margin_mm: 10
  color_rgb: [0.62, 0.64, 0.66]

part:
  shape: cylinder
  diameter_mm: 10
  length_mm: 30
  mass_g: 18.5
  friction: 0.8
  color_rgb: [0.07, 0.07, 0.08]
  specular: 0.3

occupancy:
  fill_fraction: 1.0
  position_jitter_mm: 1.0

tilt:
  fraction: 0.5
  min_deg: 1
  max_deg: 12

camera:
  width: 1280
  height: 720
  fovy_deg: 42
  distance_mm: 1500     # the paper's working limit
  tilt_deg: 25
  azimuth_deg: -90
  znear_mm: 300
  zfar_mm: 2000
  depth_unit_mm: 0.1
  depth_model: d415

robot:
  base_position_mm: [-250, 0, -22]
  link1_mm: 225
  link2_mm: 175
  z_stroke_mm: 150

gripper:
  opening_mm: 17

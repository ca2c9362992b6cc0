# The default cell with the d415 depth model's parameters fitted to the stereo model
# (scripts/fit_depth_model.py --scene scenes/default.yaml: seeds 1-3 at 0.6, 1.0 and 1.5 m).
# Its depth shares noise over 11 px, is blended over a 13 px window where a part stands less
# than 2 px of disparity out (so a 1 cm part reads drawn toward the tray), loses 5.8 % of
# samples anywhere and widens parts' edges, as the stereo model's does; see scenes/README.md
# "Camera".
# Lengths in mm and angles in degrees here (the key says so); `traytwin scene --schema`
# lists every key with its default, unit and allowed range.
seed: 1

tray:
  rows: 8
  cols: 8
  pitch_mm: 24
  # 14 mm holes for 10 mm pins: 2 mm of play per side lets a pin lean up to 15.3 deg
  hole_diameter_mm: 14
  hole_depth_mm: 15
  thickness_mm: 22
  margin_mm: 10
  color_rgb: [0.62, 0.64, 0.66]

part:
  shape: cylinder
  # 10 mm across, 30 mm long: half stands 15 mm out of the hole, enough for 12 mm pads to
  # grip it with room to spare above the tray
  diameter_mm: 10
  length_mm: 30
  mass_g: 18.5          # steel
  friction: 0.8
  color_rgb: [0.07, 0.07, 0.08]  # blackened steel
  specular: 0.3

occupancy:
  fill_fraction: 1.0
  position_jitter_mm: 1.0

tilt:
  # half the pins lean, each at a tilt drawn from this range and a random azimuth; a wedge
  # seat under the high side holds each one there
  fraction: 0.5
  min_deg: 1
  max_deg: 12

camera:
  width: 1280
  height: 720
  fovy_deg: 42          # 68.6 deg horizontally, as a D415
  distance_mm: 1000
  tilt_deg: 25          # oblique enough to see the side of each pin
  azimuth_deg: -90      # in front of the tray; rows run away from the camera
  znear_mm: 300
  zfar_mm: 2000
  depth_unit_mm: 0.1
  depth_model: d415
  noise:                # fitted_noise.yaml of the fit
    correlation_px: 11
    dropout: 0.0578
    fattening_px: 0.268
    dark_dropout: 0.0
    edge_dropout: 0.0
    window_px: 13
    texture_px: 6.0

robot:
  base_position_mm: [-250, 0, -22]   # on the table, left of the tray
  link1_mm: 225
  link2_mm: 175
  z_stroke_mm: 150

gripper:
  opening_mm: 17

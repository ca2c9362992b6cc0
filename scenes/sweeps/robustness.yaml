# Does perception hold in cells that are not the default one? Camera distance 0.5-1.6 m,
# tilt 0-40 deg and other azimuths, a turned tray, parts 4-16 mm across and 2.5-6 diameters
# long, 1-3 mm of clearance per side, tilts up to each hole's limit, half-full trays, and
# calibration errors of 3 mm / 0.5 deg. Every cell runs again with ideal depth on the same
# trays (compare), so the report tells the sensor's losses from perception's.
#   traytwin sweep scenes/sweeps/robustness.yaml --out out/sweeps/robustness --jobs 2
base: ../default.yaml
configs_per_cell: 5
scorer: physics
compare: {camera.depth_model: ideal}
cells:
  # the default cell, then the camera nearer, farther, steeper, from other sides
  - {camera.distance_mm: 1000}
  - {camera.distance_mm: 500}
  - {camera.distance_mm: 700, camera.tilt_deg: 0}
  - {camera.distance_mm: 1200, camera.tilt_deg: 40, camera.azimuth_deg: 0}
  - {camera.distance_mm: 1500}
  - {camera.distance_mm: 1600, camera.tilt_deg: 15, camera.azimuth_deg: 135}
  - {tray.yaw_deg: 45, camera.azimuth_deg: 45, camera.tilt_deg: 30, camera.distance_mm: 900, occupancy.fill_fraction: 0.75}
  # other parts: thin pins, the same in a turned tray seen from its side, small, big
  - {part.diameter_mm: 6, part.length_mm: 40, tray.hole_diameter_mm: 10}
  - {part.diameter_mm: 6, part.length_mm: 40, tray.hole_diameter_mm: 10, tray.yaw_deg: 30, camera.azimuth_deg: 30, camera.distance_mm: 1300}
  # 4 x 10 mm (2.5 diameters) in 6 mm holes, 1 mm per side, under a gripper for small parts
  - {part.diameter_mm: 4, part.length_mm: 10, tray.hole_diameter_mm: 6, tray.hole_depth_mm: 4, tray.pitch_mm: 12, tilt.max_deg: 10, occupancy.position_jitter_mm: 0.5, gripper.opening_mm: 8, camera.distance_mm: 600}
  # 4 x 24 mm (6 diameters) in 10 mm holes, 3 mm per side
  - {part.diameter_mm: 4, part.length_mm: 24, tray.hole_diameter_mm: 10, tray.hole_depth_mm: 10, tray.pitch_mm: 16, tilt.max_deg: 12, gripper.opening_mm: 10, camera.distance_mm: 800}
  # 16 x 40 mm in 20 mm holes, 6 x 6 at 30 mm pitch, a 24 mm gripper, leaning up to the holes' limit
  - {part.diameter_mm: 16, part.length_mm: 40, tray.hole_diameter_mm: 20, tray.hole_depth_mm: 20, tray.thickness_mm: 26, tray.pitch_mm: 30, tray.rows: 6, tray.cols: 6, gripper.opening_mm: 24, tilt.max_deg: 11.3, camera.distance_mm: 1200}
  # 12 x 30 mm in 14 mm holes (1 mm per side), up to the holes' limit
  - {part.diameter_mm: 12, part.length_mm: 30, tray.hole_diameter_mm: 14, occupancy.position_jitter_mm: 0.5, tilt.max_deg: 6.7, camera.distance_mm: 1000}
  # 8 x 48 mm (6 diameters) in 14 mm holes 20 deep, leaning up to 15 deg
  - {part.diameter_mm: 8, part.length_mm: 48, tray.hole_diameter_mm: 14, tray.hole_depth_mm: 20, tray.thickness_mm: 26, tilt.max_deg: 15, camera.distance_mm: 1100}
  # half a tray, every part leaning up to the holes' limit
  - {occupancy.fill_fraction: 0.5, tilt.fraction: 1, tilt.max_deg: 15}
  # calibration: the camera's pose off (the tray's calibrated pose is the world's reference),
  # the tray's off (the camera's is), and both
  - {calibration.camera_position_error_mm: 3, calibration.camera_rotation_error_deg: 0.5}
  - {calibration.tray_position_error_mm: 3, calibration.tray_rotation_error_deg: 0.5, perception.tray.reference: camera}
  - {calibration.camera_position_error_mm: 3, calibration.camera_rotation_error_deg: 0.5, calibration.tray_position_error_mm: 3, calibration.tray_rotation_error_deg: 0.5}

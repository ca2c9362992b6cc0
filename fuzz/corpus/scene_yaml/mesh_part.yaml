# The default cell with chamfered dowel pins read from a mesh file (assets/), a third of them
# tilted, and ideal depth.
seed: 7
part:
  shape: mesh
  mesh: pin_10x30_chamfered.obj   # found in assets/
  mesh_scale: 0.001               # the file is in millimetres
  mass_g: 18
tilt:
  fraction: 0.33
  min_deg: 2
  max_deg: 10
camera:
  depth_model: ideal

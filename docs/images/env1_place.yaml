env_type: 1
seed: 0
task: place
table:
  size: [1.4, 1.6, 0.05]
  center_xy: [0.45, 0.0]
target:
  name: target
  shape: !Mesh {path: ~/.cache/w2s_drake/library/v1_pyramid_5_0.obj, scale: 1.0}
  X_WO:
    translation: [0.2909686654035173, -0.4013720879386773, 0.025497001036775033]
    rotation: !Rpy
      deg: [0.2723135455378551, -0.2705219704447291, 68.8038201086836]
  mass: 0.05
  fixed: false
  rgba: [0.15, 0.75, 0.2, 1.0]
  source: pyramid/5/0
obstacles:
- name: obstacle_0
  shape: !Sphere {radius: 0.042822411214917186}
  X_WO:
    translation: [0.4958637549023308, 0.04666926816469505, 0.043022411214917185]
    rotation: !Rpy
      deg: [0.0, -0.0, 106.69095439564475]
  mass: 0.1315715386210856
  fixed: false
  rgba: [0.19268521028997834, 0.19268521028997834, 0.21268521028997836, 1.0]
  source: ''
- name: obstacle_1
  shape: !Cylinder {radius: 0.03278619470057869, length: 0.14255861616743157}
  X_WO:
    translation: [0.3224545252942817, 0.4598185000408215, 0.07148613477057386]
    rotation: !Rpy
      deg: [-0.0037749672794235257, -0.011319882828567473, 82.7631421696848]
  mass: 0.1925685508559982
  fixed: false
  rgba: [0.20489022228773635, 0.20489022228773635, 0.22489022228773636, 1.0]
  source: ''
structure: []
container:
  name: container
  shape: !Mesh {path: ~/.cache/w2s_drake/library/v1_square_bin_1_0.obj, scale: 1.0}
  X_WO:
    translation: [0.37527035633393035, 0.2628739464247553, 0.0755305887660526]
    rotation: !Rpy
      deg: [0.00019173291222627926, 2.9424399160510714e-05, 23.74804637250797]
  mass: 0.28102861942548574
  fixed: false
  rgba: [0.2, 0.45, 0.85, 1.0]
  source: square_bin/1/0

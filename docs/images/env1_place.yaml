env_type: 1
seed: 0
task: place
table:
  size: [1.4, 1.6, 0.05]
  center_xy: [0.45, 0.0]
target:
  name: target
  shape: !Mesh
    path: ~/.cache/w2s_drake/library/v1_pyramid_5_0.obj
    scale: 1.0
  X_WO:
    translation: [0.29096866532213594, -0.4013720878082319, 0.02549699704896225]
    rotation: !Rpy
      deg: [0.272313578165359, -0.2705220043858575, 68.80381775609808]
  mass: 0.05
  fixed: false
  rgba: [0.15, 0.75, 0.2, 1.0]
  source: pyramid/5/0
obstacles:
- name: obstacle_0
  shape: !Sphere
    radius: 0.042822411214917186
  X_WO:
    translation: [0.49586375503403, 0.04666926790925782, 0.043022411214917185]
    rotation: !Rpy
      deg: [0.0, -0.0, 106.69095439564475]
  mass: 0.1315715386210856
  fixed: false
  rgba: [0.19268521028997834, 0.19268521028997834, 0.21268521028997836, 1.0]
  source: ''
- name: obstacle_1
  shape: !Cylinder
    radius: 0.03278619470057869
    length: 0.14255861616743157
  X_WO:
    translation: [0.32245452548412223, 0.4598185001504302, 0.07148613476804783]
    rotation: !Rpy
      deg: [-0.003774741956831061, -0.011319953311450304, 82.76314216713732]
  mass: 0.1925685508559982
  fixed: false
  rgba: [0.20489022228773635, 0.20489022228773635, 0.22489022228773636, 1.0]
  source: ''
structure: []
container:
  name: container
  shape: !Mesh
    path: ~/.cache/w2s_drake/library/v1_square_bin_1_0.obj
    scale: 1.0
  X_WO:
    translation: [0.3752703661789806, 0.26287391418850503, 0.07553061686127696]
    rotation: !Rpy
      deg: [0.00021719554798493051, 2.6401277543706923e-05, 23.748046369049977]
  mass: 0.2810285862823584
  fixed: false
  rgba: [0.2, 0.45, 0.85, 1.0]
  source: square_bin/1/0

env_type: 1
seed: 0
task: place
table:
  size: [1.4, 1.6, 0.05]
  center_xy: [0.45, 0.0]
target:
  name: target
  shape: !Mesh
    path: /root/.cache/w2s_drake/library/v1_pyramid_5_0.obj
    scale: 1.0
  X_WO:
    translation: [0.29099240793950787, -0.4014158529580215, 0.02554424092194795]
    rotation: !Rpy
      deg: [0.31621608435126025, -0.324876345155657, 64.83788941097399]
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
    translation: [0.3224518912234888, 0.45979362591359113, 0.07149757120887652]
    rotation: !Rpy
      deg: [-0.0033431026338659195, -0.031759756190906416, 82.76362732856258]
  mass: 0.1925685508559982
  fixed: false
  rgba: [0.20489022228773635, 0.20489022228773635, 0.22489022228773636, 1.0]
  source: ''
structure: []
container:
  name: container
  shape: !Mesh
    path: /root/.cache/w2s_drake/library/v1_square_bin_1_0.obj
    scale: 1.0
  X_WO:
    translation: [0.3752708677239551, 0.26287458844337935, 0.07553128737200254]
    rotation: !Rpy
      deg: [-9.697221879181226e-05, 0.0005806610551641503, 23.748046570124682]
  mass: 0.2810285862823584
  fixed: false
  rgba: [0.2, 0.45, 0.85, 1.0]
  source: square_bin/1/0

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
    translation: [0.3180062602766674, -0.44415670980592886, 0.025551860059157404]
    rotation: !Rpy
      deg: [0.33646432989323655, 0.32048196466691076, -23.65363031047499]
  mass: 0.05
  fixed: false
  rgba: [0.15, 0.75, 0.2, 1.0]
  source: pyramid/5/0
obstacles:
- name: obstacle_0
  shape: !Sphere
    radius: 0.042822411214917186
  X_WO:
    translation: [0.40686523546523656, 0.5477218867309439, 0.043022411214917185]
    rotation: !Rpy
      deg: [0.0, -0.0, -120.71112271644579]
  mass: 0.1315715386210856
  fixed: false
  rgba: [0.19268521028997834, 0.19268521028997834, 0.21268521028997836, 1.0]
  source: ''
- name: obstacle_1
  shape: !Cylinder
    radius: 0.03278619470057869
    length: 0.14255861616743157
  X_WO:
    translation: [0.2998803251231284, 0.43283071715935645, 0.07153762003893592]
    rotation: !Rpy
      deg: [0.08644609397655677, -0.05433013370044839, 19.06117127715858]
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
    translation: [0.3752708677236623, 0.2628745884426396, 0.07553128737083]
    rotation: !Rpy
      deg: [-9.69717840036262e-05, 0.0005806606244061394, 23.748046570131176]
  mass: 0.2810285862823584
  fixed: false
  rgba: [0.2, 0.45, 0.85, 1.0]
  source: square_bin/1/0

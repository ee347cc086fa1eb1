env_type: 3
seed: 0
task: place
table:
  size: [1.4, 1.6, 0.05]
  center_xy: [0.45, 0.0]
target:
  name: target
  shape: !Mesh
    path: /root/.cache/w2s_drake/library/v1_tube_0_0.obj
    scale: 1.0
  X_WO:
    translation: [0.33190833013282034, -0.4289012995370394, 0.050304861942585564]
    rotation: !Rpy
      deg: [0.0002708574252654404, 3.4030015697609334e-05, -92.71140658159824]
  mass: 0.05
  fixed: false
  rgba: [0.15, 0.75, 0.2, 1.0]
  source: tube/0/0
obstacles:
- name: obstacle_0
  shape:
    size: [0.05874248182325431, 0.04228890512551023, 0.1753921818724061]
  X_WO:
    translation: [0.16630662488317302, 0.46113609327545513, 0.08795198404625106]
    rotation: !Rpy
      deg: [0.005570183945015308, 0.10531302529231822, -176.32906154704034]
  mass: 0.17428056310769463
  fixed: false
  rgba: [0.2288933325127036, 0.2288933325127036, 0.24889333251270362, 1.0]
  source: ''
structure:
- name: wall_0
  shape:
    size: [0.425195373458362, 0.02, 0.27399096711825927]
  X_WO:
    translation: [0.48460895268539295, -0.20808249857314864, 0.13699548355912963]
    rotation: !Rpy
      deg: [0.0, -0.0, -174.86487333031545]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: wall_1
  shape:
    size: [0.02, 0.27979942369890454, 0.34448594704412955]
  X_WO:
    translation: [0.1843741263673381, -0.10464010501144219, 0.17224297352206477]
    rotation: !Rpy
      deg: [0.0, -0.0, -174.86487333031545]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
container:
  name: container
  shape: !Mesh
    path: /root/.cache/w2s_drake/library/v1_pan_5_0.obj
    scale: 1.0
  X_WO:
    translation: [0.44632763865769093, 0.07145378160162089, 0.027489393617553818]
    rotation: !Rpy
      deg: [0.02262245756755796, -0.007617400391058765, 153.58897891984506]
  mass: 0.18793439650119376
  fixed: false
  rgba: [0.2, 0.45, 0.85, 1.0]
  source: pan/5/0

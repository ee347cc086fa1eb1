env_type: 3
seed: 0
task: place
table:
  size: [1.4, 1.6, 0.05]
  center_xy: [0.45, 0.0]
target:
  name: target
  shape: !Mesh
    path: ~/.cache/w2s_drake/library/v1_tube_0_0.obj
    scale: 1.0
  X_WO:
    translation: [0.33190791087873667, -0.42890170608618533, 0.050305163769173385]
    rotation: !Rpy
      deg: [0.000728168562270607, 0.0005215490851961513, -92.71140541271775]
  mass: 0.05
  fixed: false
  rgba: [0.15, 0.75, 0.2, 1.0]
  source: tube/0/0
obstacles:
- name: obstacle_0
  shape:
    size: [0.05874248182325431, 0.04228890512551023, 0.1753921818724061]
  X_WO:
    translation: [0.16634119172513098, 0.4610873757907765, 0.08794744924307682]
    rotation: !Rpy
      deg: [-0.030171486048473414, 0.07865131803563521, -176.35540813077924]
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
    path: ~/.cache/w2s_drake/library/v1_pan_5_0.obj
    scale: 1.0
  X_WO:
    translation: [0.44589934666288744, 0.07154823050088037, 0.027833657877688392]
    rotation: !Rpy
      deg: [0.06836199802541719, -0.006908076507792842, 153.691637402843]
  mass: 0.18793439650119376
  fixed: false
  rgba: [0.2, 0.45, 0.85, 1.0]
  source: pan/5/0

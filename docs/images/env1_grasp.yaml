env_type: 1
seed: 0
task: grasp
table:
  size: [1.4, 1.6, 0.05]
  center_xy: [0.45, 0.0]
target:
  name: target
  shape: !Mesh
    path: /root/.cache/w2s_drake/library/v1_lego_brick_6_0.obj
    scale: 1.0
  X_WO:
    translation: [0.48957296071895007, 0.220889036860525, 0.015699877459445982]
    rotation: !Rpy
      deg: [0.2798132935436625, 1.1400003329784565, -11.161351836937177]
  mass: 0.05
  fixed: false
  rgba: [0.15, 0.75, 0.2, 1.0]
  source: lego_brick/6/0
obstacles:
- name: obstacle_0
  shape:
    size: [0.08080061513528056, 0.0856889995131962, 0.04056722031657727]
  X_WO:
    translation: [0.6362321605227774, -0.046172637604810975, 0.04319052757117943]
    rotation: !Rpy
      deg: [89.9048273480195, -0.1596340232911329, 140.57134625960273]
  mass: 0.11235049267428746
  fixed: false
  rgba: [0.1483680834359497, 0.1483680834359497, 0.16836808343594972, 1.0]
  source: ''
- name: obstacle_1
  shape: !Mesh
    path: /root/.cache/w2s_drake/library/v1_bottle_1_0.obj
    scale: 1.0
  X_WO:
    translation: [0.6698100875376298, 0.2719598239663119, 0.08133699899621699]
    rotation: !Rpy
      deg: [0.001728047000838325, -0.026220606246216218, 67.65075027599183]
  mass: 0.17611262517152096
  fixed: false
  rgba: [0.13299664704950728, 0.13299664704950728, 0.1529966470495073, 1.0]
  source: bottle/1/0
- name: obstacle_2
  shape: !Mesh
    path: /root/.cache/w2s_drake/library/v1_spray_bottle_3_0.obj
    scale: 1.0
  X_WO:
    translation: [0.24185285721912875, 0.38216271840013777, 0.07941922382090906]
    rotation: !Rpy
      deg: [-0.04895384263690433, -0.07187979766644897, 13.497009741441886]
  mass: 0.16102979510715426
  fixed: false
  rgba: [0.23505259905970635, 0.23505259905970635, 0.25505259905970634, 1.0]
  source: spray_bottle/3/0
structure: []

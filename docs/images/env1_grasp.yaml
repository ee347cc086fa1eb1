env_type: 1
seed: 0
task: grasp
table:
  size: [1.4, 1.6, 0.05]
  center_xy: [0.45, 0.0]
target:
  name: target
  shape: !Mesh
    path: ~/.cache/w2s_drake/library/v1_lego_brick_6_0.obj
    scale: 1.0
  X_WO:
    translation: [0.48938567144196754, 0.22100297361583418, 0.015465951124289317]
    rotation: !Rpy
      deg: [0.14744486008045082, -0.8261121320239473, -23.76919599454372]
  mass: 0.05
  fixed: false
  rgba: [0.15, 0.75, 0.2, 1.0]
  source: lego_brick/6/0
obstacles:
- name: obstacle_0
  shape:
    size: [0.08080061513528056, 0.0856889995131962, 0.04056722031657727]
  X_WO:
    translation: [0.5937716818941863, 0.4653452543641681, 0.04319777433720491]
    rotation: !Rpy
      deg: [90.0436441405715, -0.19583508892777501, 121.55943279457152]
  mass: 0.11235049267428746
  fixed: false
  rgba: [0.1483680834359497, 0.1483680834359497, 0.16836808343594972, 1.0]
  source: ''
- name: obstacle_1
  shape: !Mesh
    path: ~/.cache/w2s_drake/library/v1_bottle_1_0.obj
    scale: 1.0
  X_WO:
    translation: [0.6226417784375979, -0.0797035758333708, 0.08134689411458773]
    rotation: !Rpy
      deg: [0.04306347556502194, -0.0066399054159613806, -27.161919176045654]
  mass: 0.17611262517152096
  fixed: false
  rgba: [0.13299664704950728, 0.13299664704950728, 0.1529966470495073, 1.0]
  source: bottle/1/0
- name: obstacle_2
  shape: !Mesh
    path: ~/.cache/w2s_drake/library/v1_spray_bottle_3_0.obj
    scale: 1.0
  X_WO:
    translation: [0.25524344886424544, -0.036468624887453976, 0.07938219286160357]
    rotation: !Rpy
      deg: [-0.0005612714489474848, -0.05890225855354065, 139.3662542983583]
  mass: 0.16102979510715426
  fixed: false
  rgba: [0.23505259905970635, 0.23505259905970635, 0.25505259905970634, 1.0]
  source: spray_bottle/3/0
structure: []

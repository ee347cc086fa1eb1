env_type: 4
seed: 0
task: grasp
table:
  size: [1.4, 1.6, 0.05]
  center_xy: [0.45, 0.0]
target:
  name: target
  shape: !Mesh {path: ~/.cache/w2s_drake/library/v1_handle_bar_6_0.obj, scale: 1.0}
  X_WO:
    translation: [0.4776953059310278, -0.05094582574496247, 0.03096166045184782]
    rotation: !Rpy
      deg: [0.05632485886116259, -0.0003849511642065856, 113.67980686222045]
  mass: 0.05
  fixed: false
  rgba: [0.15, 0.75, 0.2, 1.0]
  source: handle_bar/6/0
obstacles:
- name: obstacle_0
  shape: !Mesh {path: ~/.cache/w2s_drake/library/v1_oct_prism_1_0.obj, scale: 1.0}
  X_WO:
    translation: [0.4083117958841055, -0.08267800787374002, 0.024968531750492778]
    rotation: !Rpy
      deg: [0.0005582415395639467, 0.16684205835600563, -23.390646695134908]
  mass: 0.06376766712446447
  fixed: false
  rgba: [0.16207025584924967, 0.16207025584924967, 0.18207025584924968, 1.0]
  source: oct_prism/1/0
structure:
- name: box_wall_0
  shape: !Box
    size: [0.015, 0.262794691964224, 0.15652164162864984]
  X_WO:
    translation: [0.615564769041635, -0.1115276288865872, 0.07826082081432492]
    rotation: !Rpy
      deg: [0.0, -0.0, -19.19041897674687]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: box_wall_1
  shape: !Box
    size: [0.015, 0.262794691964224, 0.1757152977668334]
  X_WO:
    translation: [0.3085939087013747, -0.004686618664908155, 0.0878576488834167]
    rotation: !Rpy
      deg: [0.0, -0.0, -19.19041897674687]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: box_wall_2
  shape: !Box
    size: [0.3100324761669648, 0.015, 0.17181708864865608]
  X_WO:
    translation: [0.5028054772704073, 0.05890541398206961, 0.08590854432432804]
    rotation: !Rpy
      deg: [0.0, -0.0, -19.19041897674687]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: box_wall_3
  shape: !Box
    size: [0.3100324761669648, 0.015, 0.1520768656951032]
  X_WO:
    translation: [0.42135320047260255, -0.17511966153356498, 0.0760384328475516]
    rotation: !Rpy
      deg: [0.0, -0.0, -19.19041897674687]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''

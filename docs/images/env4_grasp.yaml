env_type: 4
seed: 0
task: grasp
table:
  size: [1.4, 1.6, 0.05]
  center_xy: [0.45, 0.0]
target:
  name: target
  shape: !Mesh
    path: ~/.cache/w2s_drake/library/v1_handle_bar_6_0.obj
    scale: 1.0
  X_WO:
    translation: [0.4776953165568643, -0.05094582108815879, 0.03096166348565868]
    rotation: !Rpy
      deg: [0.05634665002443255, -0.00038495638516487606, 113.6798068617086]
  mass: 0.05
  fixed: false
  rgba: [0.15, 0.75, 0.2, 1.0]
  source: handle_bar/6/0
obstacles:
- name: obstacle_0
  shape: !Mesh
    path: ~/.cache/w2s_drake/library/v1_oct_prism_1_0.obj
    scale: 1.0
  X_WO:
    translation: [0.4083117986780287, -0.08267800592547105, 0.024968534286605552]
    rotation: !Rpy
      deg: [0.0005582436993561796, 0.16684200647271036, -23.390640611852543]
  mass: 0.06376768274060277
  fixed: false
  rgba: [0.16207025584924967, 0.16207025584924967, 0.18207025584924968, 1.0]
  source: oct_prism/1/0
structure:
- name: box_wall_0
  shape:
    size: [0.015, 0.262794691889792, 0.15652164162864984]
  X_WO:
    translation: [0.615564769006487, -0.11152762887435398, 0.07826082081432492]
    rotation: !Rpy
      deg: [0.0, -0.0, -19.19041897674687]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: box_wall_1
  shape:
    size: [0.015, 0.262794691889792, 0.1757152977668334]
  X_WO:
    translation: [0.30859390873652265, -0.0046866186771413725, 0.0878576488834167]
    rotation: !Rpy
      deg: [0.0, -0.0, -19.19041897674687]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: box_wall_2
  shape:
    size: [0.3100324760925328, 0.015, 0.17181708864865608]
  X_WO:
    translation: [0.502805477258174, 0.05890541394692167, 0.08590854432432804]
    rotation: !Rpy
      deg: [0.0, -0.0, -19.19041897674687]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: box_wall_3
  shape:
    size: [0.3100324760925328, 0.015, 0.1520768656951032]
  X_WO:
    translation: [0.42135320048483577, -0.17511966149841704, 0.0760384328475516]
    rotation: !Rpy
      deg: [0.0, -0.0, -19.19041897674687]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''

env_type: 2
seed: 0
task: grasp
table:
  size: [1.4, 1.6, 0.05]
  center_xy: [0.45, 0.0]
target:
  name: target
  shape: !Mesh
    path: ~/.cache/w2s_drake/library/v1_wedge_0_0.obj
    scale: 1.0
  X_WO:
    translation: [0.499742527270031, 0.07161318736852133, 0.022384863356444455]
    rotation: !Rpy
      deg: [-0.2278747562696825, 0.14340678655137878, 21.873441512203087]
  mass: 0.05
  fixed: false
  rgba: [0.15, 0.75, 0.2, 1.0]
  source: wedge/0/0
obstacles:
- name: obstacle_0
  shape: !Mesh
    path: ~/.cache/w2s_drake/library/v1_capsule_6_0.obj
    scale: 1.0
  X_WO:
    translation: [0.397872807365922, 0.14399182120393667, 0.019062657310716498]
    rotation: !Rpy
      deg: [-0.00017451001980616456, 0.06131474319677041, 175.7061803794767]
  mass: 0.05
  fixed: false
  rgba: [0.15923264410483315, 0.15923264410483315, 0.17923264410483317, 1.0]
  source: capsule/6/0
- name: obstacle_1
  shape: !Mesh
    path: ~/.cache/w2s_drake/library/v1_gear_2_0.obj
    scale: 1.0
  X_WO:
    translation: [0.38132475800636295, -0.050363627329115604, 0.014790113113893956]
    rotation: !Rpy
      deg: [0.0006198819486488288, -1.2223680343503637e-05, -28.752486415000885]
  mass: 0.05
  fixed: false
  rgba: [0.17754302923749346, 0.17754302923749346, 0.19754302923749348, 1.0]
  source: gear/2/0
- name: obstacle_2
  shape: !Cylinder
    radius: 0.02220001614163166
    length: 0.18114453523761975
  X_WO:
    translation: [0.5361402276015651, 0.17462025051830682, 0.022484227461390605]
    rotation: !Rpy
      deg: [90.05327794183705, -0.01572955268918406, -130.41886626529535]
  mass: 0.11218677954501723
  fixed: false
  rgba: [0.22444250417901776, 0.22444250417901776, 0.24444250417901778, 1.0]
  source: ''
- name: obstacle_3
  shape: !Mesh
    path: ~/.cache/w2s_drake/library/v1_jar_4_0.obj
    scale: 1.0
  X_WO:
    translation: [0.5545451458894616, -0.14691300661936973, 0.05075281741578311]
    rotation: !Rpy
      deg: [-0.03623689981680579, -0.04845495235387603, 146.80988896799235]
  mass: 0.10304977365271324
  fixed: false
  rgba: [0.22269910819993885, 0.22269910819993885, 0.24269910819993887, 1.0]
  source: jar/4/0
- name: obstacle_4
  shape: !Cylinder
    radius: 0.027610520015267863
    length: 0.05529560301621875
  X_WO:
    translation: [0.4448711975661781, -0.1281652453886587, 0.027880204727622905]
    rotation: !Rpy
      deg: [0.06392357892727875, -0.02098795388296759, 55.31357046636569]
  mass: 0.05297239819105809
  fixed: false
  rgba: [0.14947571398743292, 0.14947571398743292, 0.16947571398743294, 1.0]
  source: ''
- name: obstacle_5
  shape: !Mesh
    path: ~/.cache/w2s_drake/library/v1_frustum_2_0.obj
    scale: 1.0
  X_WO:
    translation: [0.42942724205669436, 0.2610362156758817, 0.048465610547495624]
    rotation: !Rpy
      deg: [-0.0868439781228115, 0.03331319679615955, -106.80536080177434]
  mass: 0.05072449579808305
  fixed: false
  rgba: [0.12951618142971505, 0.12951618142971505, 0.14951618142971507, 1.0]
  source: frustum/2/0
- name: obstacle_6
  shape: !Sphere
    radius: 0.024472807615300303
  X_WO:
    translation: [0.533516548828026, 0.2843061818333707, 0.024672807615300302]
    rotation: !Rpy
      deg: [0.0, -0.0, -75.7264252002694]
  mass: 0.05
  fixed: false
  rgba: [0.12706120153634032, 0.12706120153634032, 0.14706120153634034, 1.0]
  source: ''
structure: []

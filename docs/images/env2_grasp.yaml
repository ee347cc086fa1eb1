env_type: 2
seed: 0
task: grasp
table:
  size: [1.4, 1.6, 0.05]
  center_xy: [0.45, 0.0]
target:
  name: target
  shape: !Mesh {path: ~/.cache/w2s_drake/library/v1_wedge_0_0.obj, scale: 1.0}
  X_WO:
    translation: [0.4997425296551716, 0.07161318828722589, 0.022384867670131314]
    rotation: !Rpy
      deg: [-0.22787474846003722, 0.14340636863351733, 21.873441301448867]
  mass: 0.05
  fixed: false
  rgba: [0.15, 0.75, 0.2, 1.0]
  source: wedge/0/0
obstacles:
- name: obstacle_0
  shape: !Mesh {path: ~/.cache/w2s_drake/library/v1_capsule_6_0.obj, scale: 1.0}
  X_WO:
    translation: [0.39787280575081335, 0.14399178981172953, 0.01906265477380367]
    rotation: !Rpy
      deg: [-0.00028307328249828795, 0.061314763616821685, 175.70618031489118]
  mass: 0.05
  fixed: false
  rgba: [0.15923264410483315, 0.15923264410483315, 0.17923264410483317, 1.0]
  source: capsule/6/0
- name: obstacle_1
  shape: !Mesh {path: ~/.cache/w2s_drake/library/v1_gear_2_0.obj, scale: 1.0}
  X_WO:
    translation: [0.38132475741711147, -0.05036362794931251, 0.014790113408309635]
    rotation: !Rpy
      deg: [0.000619876996502926, -1.2236349601518527e-05, -28.7524864150009]
  mass: 0.05
  fixed: false
  rgba: [0.17754302923749346, 0.17754302923749346, 0.19754302923749348, 1.0]
  source: gear/2/0
- name: obstacle_2
  shape: !Cylinder {radius: 0.02220001614163166, length: 0.18114453523761975}
  X_WO:
    translation: [0.536140227915552, 0.1746202513199171, 0.02248422746139032]
    rotation: !Rpy
      deg: [90.05327794183688, -0.015729552705780196, -130.41886626529538]
  mass: 0.11218677954501723
  fixed: false
  rgba: [0.22444250417901776, 0.22444250417901776, 0.24444250417901778, 1.0]
  source: ''
- name: obstacle_3
  shape: !Mesh {path: ~/.cache/w2s_drake/library/v1_jar_4_0.obj, scale: 1.0}
  X_WO:
    translation: [0.5545451461816826, -0.14691300907067154, 0.05075281722197584]
    rotation: !Rpy
      deg: [-0.03623704831724737, -0.0484543908290733, 146.8098889597974]
  mass: 0.10304977853926989
  fixed: false
  rgba: [0.22269910819993885, 0.22269910819993885, 0.24269910819993887, 1.0]
  source: jar/4/0
- name: obstacle_4
  shape: !Cylinder {radius: 0.027610520015267863, length: 0.05529560301621875}
  X_WO:
    translation: [0.4448711973087031, -0.12816524639952329, 0.027880204727619907]
    rotation: !Rpy
      deg: [0.06392357888775081, -0.020987953983394352, 55.31357046633223]
  mass: 0.05297239819105809
  fixed: false
  rgba: [0.14947571398743292, 0.14947571398743292, 0.16947571398743294, 1.0]
  source: ''
- name: obstacle_5
  shape: !Mesh {path: ~/.cache/w2s_drake/library/v1_frustum_2_0.obj, scale: 1.0}
  X_WO:
    translation: [0.42942724057144727, 0.2610362202121359, 0.04846561147424208]
    rotation: !Rpy
      deg: [-0.08684401147484577, 0.033313104798941055, -106.80536080195121]
  mass: 0.05072449176120433
  fixed: false
  rgba: [0.12951618142971505, 0.12951618142971505, 0.14951618142971507, 1.0]
  source: frustum/2/0
- name: obstacle_6
  shape: !Sphere {radius: 0.024472807615300303}
  X_WO:
    translation: [0.5335165490183322, 0.2843061829014739, 0.024672807615300302]
    rotation: !Rpy
      deg: [0.0, -0.0, -75.7264252002694]
  mass: 0.05
  fixed: false
  rgba: [0.12706120153634032, 0.12706120153634032, 0.14706120153634034, 1.0]
  source: ''
structure: []

env_type: 2
seed: 0
task: grasp
table:
  size: [1.4, 1.6, 0.05]
  center_xy: [0.45, 0.0]
target:
  name: target
  shape: !Mesh
    path: /root/.cache/w2s_drake/library/v1_wedge_0_0.obj
    scale: 1.0
  X_WO:
    translation: [0.4992360535453605, 0.07140834526918952, 0.02239292109477744]
    rotation: !Rpy
      deg: [-0.2230404071087441, 0.15737378585317344, 21.856317723983192]
  mass: 0.05
  fixed: false
  rgba: [0.15, 0.75, 0.2, 1.0]
  source: wedge/0/0
obstacles:
- name: obstacle_0
  shape: !Mesh
    path: /root/.cache/w2s_drake/library/v1_capsule_6_0.obj
    scale: 1.0
  X_WO:
    translation: [0.49029885448313215, 0.16447852165135607, 0.01906025516227553]
    rotation: !Rpy
      deg: [-1.1757874546434328e-10, -0.058092329955687014, -107.47731162463899]
  mass: 0.05
  fixed: false
  rgba: [0.15923264410483315, 0.15923264410483315, 0.17923264410483317, 1.0]
  source: capsule/6/0
- name: obstacle_1
  shape: !Mesh
    path: /root/.cache/w2s_drake/library/v1_gear_2_0.obj
    scale: 1.0
  X_WO:
    translation: [0.3833645923300277, 0.21118976311720403, 0.014790207465564689]
    rotation: !Rpy
      deg: [-0.0008008936636622702, 2.470287962099798e-05, -124.37000145395596]
  mass: 0.05
  fixed: false
  rgba: [0.17754302923749346, 0.17754302923749346, 0.19754302923749348, 1.0]
  source: gear/2/0
- name: obstacle_2
  shape: !Cylinder
    radius: 0.02220001614163166
    length: 0.18114453523761975
  X_WO:
    translation: [0.4570348200284185, -0.02508996354022109, 0.09078279912675005]
    rotation: !Rpy
      deg: [-0.026931676583889296, -0.0038608483948374714, 137.2942999527306]
  mass: 0.11218677954501723
  fixed: false
  rgba: [0.22444250417901776, 0.22444250417901776, 0.24444250417901778, 1.0]
  source: ''
- name: obstacle_3
  shape: !Mesh
    path: /root/.cache/w2s_drake/library/v1_jar_4_0.obj
    scale: 1.0
  X_WO:
    translation: [0.5625826440892283, -0.11398786640892003, 0.050749616401451966]
    rotation: !Rpy
      deg: [-0.052730892415874565, 0.012359334560301532, 96.32989227727572]
  mass: 0.10304977365271324
  fixed: false
  rgba: [0.22269910819993885, 0.22269910819993885, 0.24269910819993887, 1.0]
  source: jar/4/0
- name: obstacle_4
  shape: !Cylinder
    radius: 0.027610520015267863
    length: 0.05529560301621875
  X_WO:
    translation: [0.4611991998655422, 0.29209474312682465, 0.027875587721920326]
    rotation: !Rpy
      deg: [0.05739113749365937, 0.005859289972640245, -151.54786077974447]
  mass: 0.05297239819105809
  fixed: false
  rgba: [0.14947571398743292, 0.14947571398743292, 0.16947571398743294, 1.0]
  source: ''
- name: obstacle_5
  shape: !Mesh
    path: /root/.cache/w2s_drake/library/v1_frustum_2_0.obj
    scale: 1.0
  X_WO:
    translation: [0.5714744625711077, 0.22814094088085837, 0.048441558974918475]
    rotation: !Rpy
      deg: [-0.04243393461853686, -0.004409335814218354, -24.999912419612556]
  mass: 0.05072449579808305
  fixed: false
  rgba: [0.12951618142971505, 0.12951618142971505, 0.14951618142971507, 1.0]
  source: frustum/2/0
- name: obstacle_6
  shape: !Sphere
    radius: 0.024472807615300303
  X_WO:
    translation: [0.6623596460958279, 0.058863575120398484, 0.024672807615300302]
    rotation: !Rpy
      deg: [0.0, -0.0, -20.697476038958367]
  mass: 0.05
  fixed: false
  rgba: [0.12706120153634032, 0.12706120153634032, 0.14706120153634034, 1.0]
  source: ''
structure: []

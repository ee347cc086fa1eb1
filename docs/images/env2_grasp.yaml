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
    translation: [0.49923605385343456, 0.07140834573533394, 0.02239292089701845]
    rotation: !Rpy
      deg: [-0.223040313434297, 0.1573735760469536, 21.856317986233204]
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
    translation: [0.39787086356272877, 0.14399201703928022, 0.019066617227963087]
    rotation: !Rpy
      deg: [-3.4337268341080126e-11, 0.06662703304394679, 175.70618048329462]
  mass: 0.05
  fixed: false
  rgba: [0.15923264410483315, 0.15923264410483315, 0.17923264410483317, 1.0]
  source: capsule/6/0
- name: obstacle_1
  shape: !Mesh
    path: /root/.cache/w2s_drake/library/v1_gear_2_0.obj
    scale: 1.0
  X_WO:
    translation: [0.38132474516329545, -0.05036364361831603, 0.01479015608935988]
    rotation: !Rpy
      deg: [0.000702328842159407, -2.174451021252626e-05, -28.7524862494211]
  mass: 0.05
  fixed: false
  rgba: [0.17754302923749346, 0.17754302923749346, 0.19754302923749348, 1.0]
  source: gear/2/0
- name: obstacle_2
  shape: !Cylinder
    radius: 0.02220001614163166
    length: 0.18114453523761975
  X_WO:
    translation: [0.5361372545495312, 0.1746167527691148, 0.0224835017253889]
    rotation: !Rpy
      deg: [90.05281873674532, -0.0015732294980808762, -130.41883544180487]
  mass: 0.11218677954501723
  fixed: false
  rgba: [0.22444250417901776, 0.22444250417901776, 0.24444250417901778, 1.0]
  source: ''
- name: obstacle_3
  shape: !Mesh
    path: /root/.cache/w2s_drake/library/v1_jar_4_0.obj
    scale: 1.0
  X_WO:
    translation: [0.554496027133996, -0.14687810110769411, 0.050742157302758356]
    rotation: !Rpy
      deg: [-0.03333512153803167, 0.021136719245762676, 146.74174629302723]
  mass: 0.10304977365271324
  fixed: false
  rgba: [0.22269910819993885, 0.22269910819993885, 0.24269910819993887, 1.0]
  source: jar/4/0
- name: obstacle_4
  shape: !Cylinder
    radius: 0.027610520015267863
    length: 0.05529560301621875
  X_WO:
    translation: [0.44487464481374944, -0.12816875790961718, 0.027884672632777257]
    rotation: !Rpy
      deg: [0.0731582179237686, -0.022581805397338388, 55.31443146523419]
  mass: 0.05297239819105809
  fixed: false
  rgba: [0.14947571398743292, 0.14947571398743292, 0.16947571398743294, 1.0]
  source: ''
- name: obstacle_5
  shape: !Mesh
    path: /root/.cache/w2s_drake/library/v1_frustum_2_0.obj
    scale: 1.0
  X_WO:
    translation: [0.4293368467777466, 0.2610946107973514, 0.048440143273626224]
    rotation: !Rpy
      deg: [0.03950846888733128, -0.0029331844010815435, -106.73300954568452]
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

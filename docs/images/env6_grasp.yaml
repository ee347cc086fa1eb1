env_type: 6
seed: 0
task: grasp
table:
  size: [1.4, 1.6, 0.05]
  center_xy: [0.45, 0.0]
target:
  name: target
  shape: !Mesh {path: ~/.cache/w2s_drake/library/v1_handle_bar_2_0.obj, scale: 1.0}
  X_WO:
    translation: [0.4419666736785262, 0.11862412851449695, 0.11473650007012944]
    rotation: !Rpy
      deg: [0.4762490957793682, -0.0005368191484932636, -36.80750325132078]
  mass: 0.05
  fixed: false
  rgba: [0.15, 0.75, 0.2, 1.0]
  source: handle_bar/2/0
obstacles:
- name: obstacle_0
  shape: !Mesh {path: ~/.cache/w2s_drake/library/v1_cone_2_0.obj, scale: 1.0}
  X_WO:
    translation: [0.49393688266095753, 0.1965237525678672, 0.11630325433361244]
    rotation: !Rpy
      deg: [0.09526840341431786, -0.2236067045024762, 3.7997982248136744]
  mass: 0.05
  fixed: false
  rgba: [0.1302187797748214, 0.1302187797748214, 0.15021877977482143, 1.0]
  source: cone/2/0
- name: obstacle_1
  shape: !Mesh {path: ~/.cache/w2s_drake/library/v1_mallet_6_0.obj, scale: 1.0}
  X_WO:
    translation: [0.4110385274965178, 0.2312687965791504, 0.1006767779514286]
    rotation: !Rpy
      deg: [0.007035358022934584, -3.3478948827317097, 99.95498639122717]
  mass: 0.07895933766309966
  fixed: false
  rgba: [0.1813331134318285, 0.1813331134318285, 0.20133311343182853, 1.0]
  source: mallet/6/0
structure:
- name: cubby_top
  shape: !Box
    size: [0.3424958583402671, 0.4551961028015849, 0.02]
  X_WO:
    translation: [0.4932733402798635, 0.1640928329452525, 0.3346352711163508]
    rotation: !Rpy
      deg: [0.0, -0.0, 20.980260703696906]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: cubby_back
  shape: !Box
    size: [0.02, 0.4551961028015849, 0.32463527111635077]
  X_WO:
    translation: [0.6438311500480424, 0.2218270565865666, 0.16231763555817538]
    rotation: !Rpy
      deg: [0.0, -0.0, 20.980260703696906]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: cubby_side_0
  shape: !Box
    size: [0.32249585834026706, 0.02, 0.32463527111635077]
  X_WO:
    translation: [0.40602612579734065, 0.3636845049620543, 0.16231763555817538]
    rotation: !Rpy
      deg: [0.0, -0.0, 20.980260703696906]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: cubby_side_1
  shape: !Box
    size: [0.32249585834026706, 0.02, 0.32463527111635077]
  X_WO:
    translation: [0.5618464780727782, -0.042659764974715235, 0.16231763555817538]
    rotation: !Rpy
      deg: [0.0, -0.0, 20.980260703696906]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: cubby_bottom
  shape: !Box
    size: [0.32249585834026706, 0.4151961028015849, 0.07996387392896169]
  X_WO:
    translation: [0.48393630193505943, 0.16051236999366952, 0.039981936964480845]
    rotation: !Rpy
      deg: [0.0, -0.0, 20.980260703696906]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''

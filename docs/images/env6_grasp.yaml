env_type: 6
seed: 0
task: grasp
table:
  size: [1.4, 1.6, 0.05]
  center_xy: [0.45, 0.0]
target:
  name: target
  shape: !Mesh
    path: /root/.cache/w2s_drake/library/v1_handle_bar_2_0.obj
    scale: 1.0
  X_WO:
    translation: [0.4467755295423483, 0.10744783979749828, 0.11473806412406243]
    rotation: !Rpy
      deg: [-0.48524221947040164, -0.0006827279990727495, -36.8074046340931]
  mass: 0.05
  fixed: false
  rgba: [0.15, 0.75, 0.2, 1.0]
  source: handle_bar/2/0
obstacles:
- name: obstacle_0
  shape: !Mesh
    path: /root/.cache/w2s_drake/library/v1_cone_2_0.obj
    scale: 1.0
  X_WO:
    translation: [0.4954326025105081, 0.1929977260286315, 0.11625785723234494]
    rotation: !Rpy
      deg: [0.147633904376058, 0.06110041129480061, 12.67080234560277]
  mass: 0.05
  fixed: false
  rgba: [0.1302187797748214, 0.1302187797748214, 0.15021877977482143, 1.0]
  source: cone/2/0
- name: obstacle_1
  shape: !Mesh
    path: /root/.cache/w2s_drake/library/v1_mallet_6_0.obj
    scale: 1.0
  X_WO:
    translation: [0.41747389101200805, 0.21451645701423921, 0.10087212445564173]
    rotation: !Rpy
      deg: [0.10836748036011415, -3.2378990540576242, 99.9775929921383]
  mass: 0.07895933894648219
  fixed: false
  rgba: [0.1813331134318285, 0.1813331134318285, 0.20133311343182853, 1.0]
  source: mallet/6/0
structure:
- name: cubby_top
  shape:
    size: [0.3424958583094567, 0.4117667212338118, 0.02]
  X_WO:
    translation: [0.4932733402798635, 0.1640928329452525, 0.26463526719335073]
    rotation: !Rpy
      deg: [0.0, -0.0, 20.980260703696906]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: cubby_back
  shape:
    size: [0.02, 0.4117667212338118, 0.2546352671933507]
  X_WO:
    translation: [0.6438311500336585, 0.2218270565810508, 0.12731763359667536]
    rotation: !Rpy
      deg: [0.0, -0.0, 20.980260703696906]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: cubby_side_0
  shape:
    size: [0.3224958583094567, 0.02, 0.2546352671933507]
  X_WO:
    translation: [0.41380099038301926, 0.34340941491258303, 0.12731763359667536]
    rotation: !Rpy
      deg: [0.0, -0.0, 20.980260703696906]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: cubby_side_1
  shape:
    size: [0.3224958583094567, 0.02, 0.2546352671933507]
  X_WO:
    translation: [0.5540716134870995, -0.022384674925244, 0.12731763359667536]
    rotation: !Rpy
      deg: [0.0, -0.0, 20.980260703696906]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: cubby_bottom
  shape:
    size: [0.3224958583094567, 0.3717667212338118, 0.07996387392896169]
  X_WO:
    translation: [0.48393630193505943, 0.16051236999366952, 0.039981936964480845]
    rotation: !Rpy
      deg: [0.0, -0.0, 20.980260703696906]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''

env_type: 6
seed: 0
task: grasp
table:
  size: [1.4, 1.6, 0.05]
  center_xy: [0.45, 0.0]
target:
  name: target
  shape: !Mesh
    path: ~/.cache/w2s_drake/library/v1_handle_bar_2_0.obj
    scale: 1.0
  X_WO:
    translation: [0.446601153307298, 0.10721459889380691, 0.11466283005727854]
    rotation: !Rpy
      deg: [0.00018999435502179833, -0.00047617400820141166, -36.807491461862334]
  mass: 0.05
  fixed: false
  rgba: [0.15, 0.75, 0.2, 1.0]
  source: handle_bar/2/0
obstacles:
- name: obstacle_0
  shape: !Mesh
    path: ~/.cache/w2s_drake/library/v1_cone_2_0.obj
    scale: 1.0
  X_WO:
    translation: [0.4953049063976721, 0.19301829358407654, 0.11622556624905893]
    rotation: !Rpy
      deg: [0.07660713903147809, -0.06572193341432642, 13.500818163429393]
  mass: 0.05
  fixed: false
  rgba: [0.1302187797748214, 0.1302187797748214, 0.15021877977482143, 1.0]
  source: cone/2/0
- name: obstacle_1
  shape: !Mesh
    path: ~/.cache/w2s_drake/library/v1_mallet_6_0.obj
    scale: 1.0
  X_WO:
    translation: [0.41749256058252204, 0.21449397744946055, 0.1006767415656818]
    rotation: !Rpy
      deg: [0.0069880518240449515, -3.347895251757795, 99.95759673495701]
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

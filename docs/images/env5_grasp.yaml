env_type: 5
seed: 0
task: grasp
table:
  size: [1.4, 1.6, 0.05]
  center_xy: [0.45, 0.0]
target:
  name: target
  shape: !Mesh
    path: ~/.cache/w2s_drake/library/v1_cone_5_0.obj
    scale: 1.0
  X_WO:
    translation: [0.5534125220821853, -0.017353280247271716, 0.1792544499918352]
    rotation: !Rpy
      deg: [-0.1580090165498563, -0.055897236470378975, -10.286250192521242]
  mass: 0.05
  fixed: false
  rgba: [0.15, 0.75, 0.2, 1.0]
  source: cone/5/0
obstacles:
- name: obstacle_0
  shape: !Mesh
    path: ~/.cache/w2s_drake/library/v1_wine_bottle_1_0.obj
    scale: 1.0
  X_WO:
    translation: [0.1265809094287013, -0.27845655086275495, 0.11793669766800666]
    rotation: !Rpy
      deg: [0.0017763761772293738, -0.01569682596027484, 51.190847548606854]
  mass: 0.20873398705085178
  fixed: false
  rgba: [0.1979036454308153, 0.1979036454308153, 0.2179036454308153, 1.0]
  source: wine_bottle/1/0
- name: obstacle_1
  shape: !Cylinder
    radius: 0.043815773669938156
    length: 0.06924956612423583
  X_WO:
    translation: [0.5622258233957662, 0.089311378204385, 0.18558797136294616]
    rotation: !Rpy
      deg: [90.07186037675477, 1.9300453801839326e-05, 179.825374774055]
  mass: 0.16706592895821762
  fixed: false
  rgba: [0.1397569715939379, 0.1397569715939379, 0.15975697159393792, 1.0]
  source: ''
- name: obstacle_2
  shape: !Sphere
    radius: 0.0364761271689313
  X_WO:
    translation: [0.27965186500175354, 0.12237686861785552, 0.036676127168931295]
    rotation: !Rpy
      deg: [0.0, -0.0, 6.309629863116223]
  mass: 0.0813157672414353
  fixed: false
  rgba: [0.22916872130483879, 0.22916872130483879, 0.2491687213048388, 1.0]
  source: ''
structure:
- name: shelf_board
  shape:
    size: [0.21670409935308085, 0.5553112195971059, 0.02]
  X_WO:
    translation: [0.5144508094157073, -0.10181221441510563, 0.13152880575687695]
    rotation: !Rpy
      deg: [0.0, -0.0, -19.637546187185162]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: shelf_top
  shape:
    size: [0.21670409935308085, 0.5553112195971059, 0.02]
  X_WO:
    translation: [0.5144508094157073, -0.10181221441510563, 0.3732907076847276]
    rotation: !Rpy
      deg: [0.0, -0.0, -19.637546187185162]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: shelf_side_0
  shape:
    size: [0.21670409935308085, 0.02, 0.3832907076847276]
  X_WO:
    translation: [0.6111228942913015, 0.1691126051463057, 0.1916453538423638]
    rotation: !Rpy
      deg: [0.0, -0.0, -19.637546187185162]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: shelf_side_1
  shape:
    size: [0.21670409935308085, 0.02, 0.3832907076847276]
  X_WO:
    translation: [0.41777872454011306, -0.3727370339765169, 0.1916453538423638]
    rotation: !Rpy
      deg: [0.0, -0.0, -19.637546187185162]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: shelf_back
  shape:
    size: [0.02, 0.595311219597106, 0.3832907076847276]
  X_WO:
    translation: [0.6259191994317924, -0.14158664954447267, 0.1916453538423638]
    rotation: !Rpy
      deg: [0.0, -0.0, -19.637546187185162]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''

env_type: 5
seed: 0
task: grasp
table:
  size: [1.4, 1.6, 0.05]
  center_xy: [0.45, 0.0]
target:
  name: target
  shape: !Mesh {path: ~/.cache/w2s_drake/library/v1_cone_5_0.obj, scale: 1.0}
  X_WO:
    translation: [0.5534125219846305, -0.017353280400405582, 0.17925444532064905]
    rotation: !Rpy
      deg: [-0.15800877453698112, -0.05589738002448772, -10.286250211137217]
  mass: 0.05
  fixed: false
  rgba: [0.15, 0.75, 0.2, 1.0]
  source: cone/5/0
obstacles:
- name: obstacle_0
  shape: !Mesh {path: ~/.cache/w2s_drake/library/v1_wine_bottle_1_0.obj, scale: 1.0}
  X_WO:
    translation: [0.43873853626707376, -0.3009867650889077, 0.2594636863092288]
    rotation: !Rpy
      deg: [0.012403396929315877, 0.0007534185187300212, 176.8338341772651]
  mass: 0.20873398095453624
  fixed: false
  rgba: [0.1979036454308153, 0.1979036454308153, 0.2179036454308153, 1.0]
  source: wine_bottle/1/0
- name: obstacle_1
  shape: !Cylinder {radius: 0.043815773669938156, length: 0.06924956612423583}
  X_WO:
    translation: [0.4377558655528738, -0.20831133852262002, 0.17644658346821496]
    rotation: !Rpy
      deg: [-0.013483478818016058, 0.12095767138604341, 94.49638782171424]
  mass: 0.16706592895821762
  fixed: false
  rgba: [0.1397569715939379, 0.1397569715939379, 0.15975697159393792, 1.0]
  source: ''
- name: obstacle_2
  shape: !Sphere {radius: 0.0364761271689313}
  X_WO:
    translation: [0.29543774051529237, -0.008576429982103423, 0.036676127168931295]
    rotation: !Rpy
      deg: [0.0, -0.0, -123.93665687165104]
  mass: 0.0813157672414353
  fixed: false
  rgba: [0.22916872130483879, 0.22916872130483879, 0.2491687213048388, 1.0]
  source: ''
structure:
- name: shelf_board
  shape: !Box
    size: [0.21670409417561434, 0.5553112195971059, 0.02]
  X_WO:
    translation: [0.5144508094157073, -0.10181221441510563, 0.13152880575687695]
    rotation: !Rpy
      deg: [0.0, -0.0, -19.637546187185162]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: shelf_top
  shape: !Box
    size: [0.21670409417561434, 0.5553112195971059, 0.02]
  X_WO:
    translation: [0.5144508094157073, -0.10181221441510563, 0.42329069850472767]
    rotation: !Rpy
      deg: [0.0, -0.0, -19.637546187185162]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: shelf_side_0
  shape: !Box
    size: [0.21670409417561434, 0.02, 0.4332906985047277]
  X_WO:
    translation: [0.6111228942913015, 0.1691126051463057, 0.21664534925236384]
    rotation: !Rpy
      deg: [0.0, -0.0, -19.637546187185162]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: shelf_side_1
  shape: !Box
    size: [0.21670409417561434, 0.02, 0.4332906985047277]
  X_WO:
    translation: [0.41777872454011306, -0.3727370339765169, 0.21664534925236384]
    rotation: !Rpy
      deg: [0.0, -0.0, -19.637546187185162]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: shelf_back
  shape: !Box
    size: [0.02, 0.595311219597106, 0.4332906985047277]
  X_WO:
    translation: [0.6259191969936265, -0.1415866486744801, 0.21664534925236384]
    rotation: !Rpy
      deg: [0.0, -0.0, -19.637546187185162]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''

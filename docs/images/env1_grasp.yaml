env_type: 1
seed: 0
task: grasp
table:
  size: [1.4, 1.6, 0.05]
  center_xy: [0.45, 0.0]
target:
  name: target
  shape: !Mesh
    path: /root/.cache/w2s_drake/library/v1_lego_brick_6_0.obj
    scale: 1.0
  X_WO:
    translation: [0.48957296071871126, 0.22088903686067105, 0.0156998774592503]
    rotation: !Rpy
      deg: [0.2798132938886724, 1.1400003308590994, -11.16135183660104]
  mass: 0.05
  fixed: false
  rgba: [0.15, 0.75, 0.2, 1.0]
  source: lego_brick/6/0
obstacles:
- name: obstacle_0
  shape:
    size: [0.08080061513528056, 0.0856889995131962, 0.04056722031657727]
  X_WO:
    translation: [0.5936505196981259, 0.46534770098037853, 0.043190705467454175]
    rotation: !Rpy
      deg: [90.09532979067002, -0.15980821561614206, 121.8446842973667]
  mass: 0.11235049267428746
  fixed: false
  rgba: [0.1483680834359497, 0.1483680834359497, 0.16836808343594972, 1.0]
  source: ''
- name: obstacle_1
  shape: !Mesh
    path: /root/.cache/w2s_drake/library/v1_bottle_1_0.obj
    scale: 1.0
  X_WO:
    translation: [0.622773160563332, -0.07959661367348896, 0.08136781680989054]
    rotation: !Rpy
      deg: [-0.0681659197633285, 0.04226926673812255, -27.06089171761624]
  mass: 0.17611262517152096
  fixed: false
  rgba: [0.13299664704950728, 0.13299664704950728, 0.1529966470495073, 1.0]
  source: bottle/1/0
- name: obstacle_2
  shape: !Mesh
    path: /root/.cache/w2s_drake/library/v1_spray_bottle_3_0.obj
    scale: 1.0
  X_WO:
    translation: [0.2552299739600081, -0.036301067631955765, 0.0794009840405186]
    rotation: !Rpy
      deg: [-0.02745752336221299, 0.06142146034562875, 139.48089619259292]
  mass: 0.16102979510715426
  fixed: false
  rgba: [0.23505259905970635, 0.23505259905970635, 0.25505259905970634, 1.0]
  source: spray_bottle/3/0
structure: []

env_type: 1
seed: 0
task: grasp
table:
  size: [1.4, 1.6, 0.05]
  center_xy: [0.45, 0.0]
target:
  name: target
  shape: !Mesh {path: ~/.cache/w2s_drake/library/v1_lego_brick_6_0.obj, scale: 1.0}
  X_WO:
    translation: [0.4893856714515653, 0.22100297360788843, 0.015465951048807162]
    rotation: !Rpy
      deg: [0.1474448403485329, -0.8261119923980019, -23.76919340507877]
  mass: 0.05
  fixed: false
  rgba: [0.15, 0.75, 0.2, 1.0]
  source: lego_brick/6/0
obstacles:
- name: obstacle_0
  shape: !Box
    size: [0.08080061513528056, 0.0856889995131962, 0.04056722031657727]
  X_WO:
    translation: [0.5937716818941714, 0.4653452543642139, 0.0431977743372345]
    rotation: !Rpy
      deg: [90.04364414055223, -0.19583508897958657, 121.5594327945612]
  mass: 0.11235049267428746
  fixed: false
  rgba: [0.1483680834359497, 0.1483680834359497, 0.16836808343594972, 1.0]
  source: ''
- name: obstacle_1
  shape: !Mesh {path: ~/.cache/w2s_drake/library/v1_bottle_1_0.obj, scale: 1.0}
  X_WO:
    translation: [0.6226417718323211, -0.07970357950713901, 0.0813468975208406]
    rotation: !Rpy
      deg: [0.04306930462749082, -0.006641122555448641, -27.16191917007833]
  mass: 0.1761126297103381
  fixed: false
  rgba: [0.13299664704950728, 0.13299664704950728, 0.1529966470495073, 1.0]
  source: bottle/1/0
- name: obstacle_2
  shape: !Mesh {path: ~/.cache/w2s_drake/library/v1_spray_bottle_3_0.obj, scale: 1.0}
  X_WO:
    translation: [0.2552434484795141, -0.03646862496531365, 0.079382192853441]
    rotation: !Rpy
      deg: [-0.0005613501024999244, -0.05890210269986022, 139.3662542694756]
  mass: 0.16102977818208172
  fixed: false
  rgba: [0.23505259905970635, 0.23505259905970635, 0.25505259905970634, 1.0]
  source: spray_bottle/3/0
structure: []

env_type: 5
seed: 0
task: place
table:
  size: [1.4, 1.6, 0.05]
  center_xy: [0.45, 0.0]
target:
  name: target
  shape: !Mesh {path: ~/.cache/w2s_drake/library/v1_teardrop_1_0.obj, scale: 1.0}
  X_WO:
    translation: [0.3196351641024577, 0.38130028955525574, 0.060290993316]
    rotation: !Rpy
      deg: [1.6117058826204634e-07, -5.9460861641729665e-09, 110.90605754811051]
  mass: 0.06776096502691875
  fixed: false
  rgba: [0.15, 0.75, 0.2, 1.0]
  source: teardrop/1/0
obstacles: []
structure:
- name: shelf_board
  shape: !Box
    size: [0.3226859779974902, 0.5917989653264298, 0.02]
  X_WO:
    translation: [0.559529550267657, -0.26579325100465073, 0.0471177479127576]
    rotation: !Rpy
      deg: [0.0, -0.0, -45.648510707692516]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: shelf_top
  shape: !Box
    size: [0.3226859779974902, 0.5917989653264298, 0.02]
  X_WO:
    translation: [0.559529550267657, -0.26579325100465073, 0.6253709409197522]
    rotation: !Rpy
      deg: [0.0, -0.0, -45.648510707692516]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: shelf_side_0
  shape: !Box
    size: [0.3226859779974902, 0.02, 0.6353709409197522]
  X_WO:
    translation: [0.7782675052696031, -0.05195171964278183, 0.3176854704598761]
    rotation: !Rpy
      deg: [0.0, -0.0, -45.648510707692516]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: shelf_side_1
  shape: !Box
    size: [0.3226859779974902, 0.02, 0.6353709409197522]
  X_WO:
    translation: [0.34079159526571107, -0.47963478236651963, 0.3176854704598761]
    rotation: !Rpy
      deg: [0.0, -0.0, -45.648510707692516]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: shelf_back
  shape: !Box
    size: [0.02, 0.6317989653264299, 0.6353709409197522]
  X_WO:
    translation: [0.6793082659314269, -0.3883145926270875, 0.3176854704598761]
    rotation: !Rpy
      deg: [0.0, -0.0, -45.648510707692516]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
container:
  name: container
  shape: !Mesh {path: ~/.cache/w2s_drake/library/v1_tapered_bin_6_0.obj, scale: 1.0}
  X_WO:
    translation: [0.47690160453033753, -0.38424867834777937, 0.1088204701766915]
    rotation: !Rpy
      deg: [0.0689614763953849, 0.04571458403911216, -169.31446754732565]
  mass: 0.21902497743591876
  fixed: false
  rgba: [0.2, 0.45, 0.85, 1.0]
  source: tapered_bin/6/0

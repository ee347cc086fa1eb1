env_type: 5
seed: 0
task: place
table:
  size: [1.4, 1.6, 0.05]
  center_xy: [0.45, 0.0]
target:
  name: target
  shape: !Mesh
    path: ~/.cache/w2s_drake/library/v1_teardrop_1_0.obj
    scale: 1.0
  X_WO:
    translation: [0.3196351628396962, 0.38130029126686316, 0.060290989999999996]
    rotation: !Rpy
      deg: [-1.8298972771007255e-07, 4.883967974413839e-08, 110.90605754811051]
  mass: 0.06776096641186116
  fixed: false
  rgba: [0.15, 0.75, 0.2, 1.0]
  source: teardrop/1/0
obstacles: []
structure:
- name: shelf_board
  shape:
    size: [0.32268598236058155, 0.5917989653264298, 0.02]
  X_WO:
    translation: [0.559529550267657, -0.26579325100465073, 0.0471177479127576]
    rotation: !Rpy
      deg: [0.0, -0.0, -45.648510707692516]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: shelf_top
  shape:
    size: [0.32268598236058155, 0.5917989653264298, 0.02]
  X_WO:
    translation: [0.559529550267657, -0.26579325100465073, 0.5753709352257521]
    rotation: !Rpy
      deg: [0.0, -0.0, -45.648510707692516]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: shelf_side_0
  shape:
    size: [0.32268598236058155, 0.02, 0.5853709352257521]
  X_WO:
    translation: [0.7782675052696031, -0.05195171964278183, 0.29268546761287606]
    rotation: !Rpy
      deg: [0.0, -0.0, -45.648510707692516]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: shelf_side_1
  shape:
    size: [0.32268598236058155, 0.02, 0.5853709352257521]
  X_WO:
    translation: [0.34079159526571107, -0.47963478236651963, 0.29268546761287606]
    rotation: !Rpy
      deg: [0.0, -0.0, -45.648510707692516]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: shelf_back
  shape:
    size: [0.02, 0.6317989653264299, 0.5853709352257521]
  X_WO:
    translation: [0.6793082674564542, -0.38831459418703407, 0.29268546761287606]
    rotation: !Rpy
      deg: [0.0, -0.0, -45.648510707692516]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
container:
  name: container
  shape: !Mesh
    path: ~/.cache/w2s_drake/library/v1_tapered_bin_6_0.obj
    scale: 1.0
  X_WO:
    translation: [0.4769016045558198, -0.3842486787986776, 0.10882047042822507]
    rotation: !Rpy
      deg: [0.06896107416130828, 0.04571494466665262, -169.31446763857392]
  mass: 0.2190249805724949
  fixed: false
  rgba: [0.2, 0.45, 0.85, 1.0]
  source: tapered_bin/6/0

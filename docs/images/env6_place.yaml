env_type: 6
seed: 0
task: place
table:
  size: [1.4, 1.6, 0.05]
  center_xy: [0.45, 0.0]
target:
  name: target
  shape: !Mesh
    path: ~/.cache/w2s_drake/library/v1_wedge_5_0.obj
    scale: 1.0
  X_WO:
    translation: [0.2952576100189245, -0.3955959645047383, 0.027791036699784236]
    rotation: !Rpy
      deg: [-0.3213613659712932, -0.1383060604146163, 32.46780125184974]
  mass: 0.05916889144691899
  fixed: false
  rgba: [0.15, 0.75, 0.2, 1.0]
  source: wedge/5/0
obstacles:
- name: obstacle_0
  shape: !Cylinder
    radius: 0.023134429877357567
    length: 0.16903611266399848
  X_WO:
    translation: [0.36222122533655104, 0.3188350343598188, 0.09022030003804257]
    rotation: !Rpy
      deg: [90.05627103818581, -0.0045830976317827775, 29.288585979867037]
  mass: 0.1136859939612484
  fixed: false
  rgba: [0.15866108969292064, 0.15866108969292064, 0.17866108969292066, 1.0]
  source: ''
structure:
- name: cubby_top
  shape:
    size: [0.44824556822001443, 0.5374253675915528, 0.02]
  X_WO:
    translation: [0.5057137537016491, 0.2930603582370729, 0.40339053637194855]
    rotation: !Rpy
      deg: [0.0, -0.0, 43.120162344979505]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: cubby_back
  shape:
    size: [0.02, 0.5374253675915528, 0.39339053637194854]
  X_WO:
    translation: [0.6620066390987782, 0.4394198493856164, 0.19669526818597427]
    rotation: !Rpy
      deg: [0.0, -0.0, 43.120162344979505]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: cubby_side_0
  shape:
    size: [0.4282455682200144, 0.02, 0.39339053637194854]
  X_WO:
    translation: [0.3215764804456711, 0.4750650761832478, 0.19669526818597427]
    rotation: !Rpy
      deg: [0.0, -0.0, 43.120162344979505]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: cubby_side_1
  shape:
    size: [0.4282455682200144, 0.02, 0.39339053637194854]
  X_WO:
    translation: [0.6752525912006145, 0.09738502679155638, 0.19669526818597427]
    rotation: !Rpy
      deg: [0.0, -0.0, 43.120162344979505]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: cubby_bottom
  shape:
    size: [0.4282455682200144, 0.49742536759155276, 0.0668028748898613]
  X_WO:
    translation: [0.4984145358231428, 0.28622505148740207, 0.03340143744493065]
    rotation: !Rpy
      deg: [0.0, -0.0, 43.120162344979505]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
container:
  name: container
  shape: !Mesh
    path: ~/.cache/w2s_drake/library/v1_pan_4_0.obj
    scale: 1.0
  X_WO:
    translation: [0.5121545690412023, 0.3083187058046695, 0.0904861522948191]
    rotation: !Rpy
      deg: [-0.06155404199643436, -0.07876220104511916, 139.71380262792366]
  mass: 0.12590128338041995
  fixed: false
  rgba: [0.2, 0.45, 0.85, 1.0]
  source: pan/4/0

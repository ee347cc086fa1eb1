env_type: 6
seed: 0
task: place
table:
  size: [1.4, 1.6, 0.05]
  center_xy: [0.45, 0.0]
target:
  name: target
  shape: !Mesh
    path: /root/.cache/w2s_drake/library/v1_wedge_5_0.obj
    scale: 1.0
  X_WO:
    translation: [0.30472419269113615, -0.39948018098008997, 0.027794769846661432]
    rotation: !Rpy
      deg: [-0.4639523275288904, -0.06534718994580416, -113.52038982563872]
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
    translation: [0.33116363147050426, 0.3933852710655796, 0.15157395805436016]
    rotation: !Rpy
      deg: [-0.005029677533767875, 0.13178735497048638, 133.1739347858534]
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
    path: /root/.cache/w2s_drake/library/v1_pan_4_0.obj
    scale: 1.0
  X_WO:
    translation: [0.512647231993763, 0.3080063775953704, 0.09030161860174467]
    rotation: !Rpy
      deg: [0.05308944016257034, 0.07134205749825262, 139.55980105294972]
  mass: 0.12590128338041995
  fixed: false
  rgba: [0.2, 0.45, 0.85, 1.0]
  source: pan/4/0

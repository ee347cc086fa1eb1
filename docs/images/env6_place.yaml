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
    translation: [0.29366494955111605, -0.3955992728737132, 0.027618291676404776]
    rotation: !Rpy
      deg: [-0.061101798201928, 0.08101596222496854, 30.99782318540985]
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
    translation: [0.3622225610097343, 0.318835574403766, 0.0902203018375518]
    rotation: !Rpy
      deg: [90.0562722582447, -0.0004749639962664242, 29.288584637366565]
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
    translation: [0.5126472319984382, 0.30800637760498206, 0.09030161859352379]
    rotation: !Rpy
      deg: [0.0530894331568516, 0.07134204993985303, 139.55980104849198]
  mass: 0.12590128338041995
  fixed: false
  rgba: [0.2, 0.45, 0.85, 1.0]
  source: pan/4/0

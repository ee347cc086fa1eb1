env_type: 6
seed: 0
task: place
table:
  size: [1.4, 1.6, 0.05]
  center_xy: [0.45, 0.0]
target:
  name: target
  shape: !Mesh {path: ~/.cache/w2s_drake/library/v1_wedge_5_0.obj, scale: 1.0}
  X_WO:
    translation: [0.2952576095635699, -0.3955959653314525, 0.02779103496278975]
    rotation: !Rpy
      deg: [-0.32136125970249524, -0.1383057599743238, 32.46780150161243]
  mass: 0.05916888344352631
  fixed: false
  rgba: [0.15, 0.75, 0.2, 1.0]
  source: wedge/5/0
obstacles:
- name: obstacle_0
  shape: !Cylinder {radius: 0.023134429877357567, length: 0.16903611266399848}
  X_WO:
    translation: [0.3622212253340768, 0.3188350343601155, 0.09022030003804257]
    rotation: !Rpy
      deg: [90.05627103818584, -0.004583097634696166, 29.28858597986704]
  mass: 0.1136859939612484
  fixed: false
  rgba: [0.15866108969292064, 0.15866108969292064, 0.17866108969292066, 1.0]
  source: ''
structure:
- name: cubby_top
  shape: !Box
    size: [0.44824556822527123, 0.5374253675968096, 0.02]
  X_WO:
    translation: [0.5057137537016491, 0.2930603582370729, 0.4733905334299486]
    rotation: !Rpy
      deg: [0.0, -0.0, 43.120162344979505]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: cubby_back
  shape: !Box
    size: [0.02, 0.5374253675968096, 0.46339053342994857]
  X_WO:
    translation: [0.6620066391006968, 0.439419849387413, 0.23169526671497429]
    rotation: !Rpy
      deg: [0.0, -0.0, 43.120162344979505]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: cubby_side_0
  shape: !Box
    size: [0.4282455682252712, 0.02, 0.46339053342994857]
  X_WO:
    translation: [0.3215764804438745, 0.4750650761851663, 0.23169526671497429]
    rotation: !Rpy
      deg: [0.0, -0.0, 43.120162344979505]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: cubby_side_1
  shape: !Box
    size: [0.4282455682252712, 0.02, 0.46339053342994857]
  X_WO:
    translation: [0.6752525912024111, 0.09738502678963785, 0.23169526671497429]
    rotation: !Rpy
      deg: [0.0, -0.0, 43.120162344979505]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: cubby_bottom
  shape: !Box
    size: [0.4282455682252712, 0.49742536759680955, 0.0668028748898613]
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
  shape: !Mesh {path: ~/.cache/w2s_drake/library/v1_pan_4_0.obj, scale: 1.0}
  X_WO:
    translation: [0.5121545688804043, 0.308318706073898, 0.09048615095520385]
    rotation: !Rpy
      deg: [-0.061553756009621236, -0.0787617812813073, 139.7138024675632]
  mass: 0.12590127447224167
  fixed: false
  rgba: [0.2, 0.45, 0.85, 1.0]
  source: pan/4/0

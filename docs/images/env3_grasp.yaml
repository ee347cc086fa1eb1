env_type: 3
seed: 0
task: grasp
table:
  size: [1.4, 1.6, 0.05]
  center_xy: [0.45, 0.0]
target:
  name: target
  shape: !Mesh
    path: ~/.cache/w2s_drake/library/v1_l_profile_6_0.obj
    scale: 1.0
  X_WO:
    translation: [0.5645484224571338, -0.1492875006740257, 0.013855692942694633]
    rotation: !Rpy
      deg: [-0.07964130082067887, 0.20417359894303866, -130.3414319775548]
  mass: 0.05
  fixed: false
  rgba: [0.15, 0.75, 0.2, 1.0]
  source: l_profile/6/0
obstacles:
- name: obstacle_0
  shape: !Mesh
    path: ~/.cache/w2s_drake/library/v1_cup_4_0.obj
    scale: 1.0
  X_WO:
    translation: [0.3987688595708023, -0.13728786445853636, 0.052718461162404764]
    rotation: !Rpy
      deg: [-0.0033897787171832706, 0.0029665192842881524, 0.43866927791944577]
  mass: 0.05
  fixed: false
  rgba: [0.22732845928812698, 0.22732845928812698, 0.247328459288127, 1.0]
  source: cup/4/0
structure:
- name: wall_0
  shape:
    size: [0.37478350191261167, 0.02, 0.38769799539071415]
  X_WO:
    translation: [0.7270472394020823, -0.12682441063673866, 0.19384899769535707]
    rotation: !Rpy
      deg: [0.0, -0.0, -65.92514092823575]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: wall_1
  shape:
    size: [0.02, 0.2911970899372611, 0.4316527368468492]
  X_WO:
    translation: [0.6543904852819566, -0.2966133103094393, 0.2158263684234246]
    rotation: !Rpy
      deg: [0.0, -0.0, -65.92514092823575]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''

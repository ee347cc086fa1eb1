env_type: 3
seed: 0
task: grasp
table:
  size: [1.4, 1.6, 0.05]
  center_xy: [0.45, 0.0]
target:
  name: target
  shape: !Mesh {path: ~/.cache/w2s_drake/library/v1_l_profile_6_0.obj, scale: 1.0}
  X_WO:
    translation: [0.5645484224211152, -0.14928750056834386, 0.01385569349101744]
    rotation: !Rpy
      deg: [-0.07964120137993702, 0.20417375967477805, -130.34143188305273]
  mass: 0.05
  fixed: false
  rgba: [0.15, 0.75, 0.2, 1.0]
  source: l_profile/6/0
obstacles:
- name: obstacle_0
  shape: !Mesh {path: ~/.cache/w2s_drake/library/v1_cup_4_0.obj, scale: 1.0}
  X_WO:
    translation: [0.39876885795050554, -0.1372878671614863, 0.05271846151084765]
    rotation: !Rpy
      deg: [-0.0033867242418393856, 0.002966364373240536, 0.43866927787398385]
  mass: 0.05
  fixed: false
  rgba: [0.22732845928812698, 0.22732845928812698, 0.247328459288127, 1.0]
  source: cup/4/0
structure:
- name: wall_0
  shape: !Box
    size: [0.37478350191261167, 0.02, 0.38769799539071415]
  X_WO:
    translation: [0.7270472418594657, -0.12682440953879176, 0.19384899769535707]
    rotation: !Rpy
      deg: [0.0, -0.0, -65.92514092823575]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: wall_1
  shape: !Box
    size: [0.02, 0.2911970899372611, 0.4316527368468492]
  X_WO:
    translation: [0.654390488837287, -0.2966133116688758, 0.2158263684234246]
    rotation: !Rpy
      deg: [0.0, -0.0, -65.92514092823575]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''

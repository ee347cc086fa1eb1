env_type: 3
seed: 0
task: place
table:
  size: [1.4, 1.6, 0.05]
  center_xy: [0.45, 0.0]
target:
  name: target
  shape: !Mesh {path: ~/.cache/w2s_drake/library/v1_tube_0_0.obj, scale: 1.0}
  X_WO:
    translation: [0.3319079117357972, -0.42890170632236263, 0.05030516376924538]
    rotation: !Rpy
      deg: [0.0007281710998061874, 0.0005215452073889155, -92.71140541271836]
  mass: 0.05
  fixed: false
  rgba: [0.15, 0.75, 0.2, 1.0]
  source: tube/0/0
obstacles:
- name: obstacle_0
  shape: !Box
    size: [0.05874248182325431, 0.04228890512551023, 0.1753921818724061]
  X_WO:
    translation: [0.16634119174754333, 0.4610873757590567, 0.08794744924310803]
    rotation: !Rpy
      deg: [-0.030171486159856438, 0.0786513180164051, -176.3554081307769]
  mass: 0.17428056310769463
  fixed: false
  rgba: [0.2288933325127036, 0.2288933325127036, 0.24889333251270362, 1.0]
  source: ''
structure:
- name: wall_0
  shape: !Box
    size: [0.425195373458362, 0.02, 0.27399096711825927]
  X_WO:
    translation: [0.4846089526823106, -0.20808249853884886, 0.13699548355912963]
    rotation: !Rpy
      deg: [0.0, -0.0, -174.86487333031545]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: wall_1
  shape: !Box
    size: [0.02, 0.27979942369890454, 0.34448594704412955]
  X_WO:
    translation: [0.18437412639855552, -0.10464010497406002, 0.17224297352206477]
    rotation: !Rpy
      deg: [0.0, -0.0, -174.86487333031545]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
container:
  name: container
  shape: !Mesh {path: ~/.cache/w2s_drake/library/v1_pan_5_0.obj, scale: 1.0}
  X_WO:
    translation: [0.4458993469332783, 0.071548229909157, 0.027833658236962364]
    rotation: !Rpy
      deg: [0.0683624178677061, -0.006907950215718454, 153.69163766363346]
  mass: 0.18793438393042927
  fixed: false
  rgba: [0.2, 0.45, 0.85, 1.0]
  source: pan/5/0

env_type: 4
seed: 0
task: place
table:
  size: [1.4, 1.6, 0.05]
  center_xy: [0.45, 0.0]
target:
  name: target
  shape: !Mesh
    path: ~/.cache/w2s_drake/library/v1_pyramid_6_0.obj
    scale: 1.0
  X_WO:
    translation: [0.3347900394829976, -0.41086740238249286, 0.04502908353282596]
    rotation: !Rpy
      deg: [0.13325897570192027, 0.12841604430666706, 73.07529447624341]
  mass: 0.05
  fixed: false
  rgba: [0.15, 0.75, 0.2, 1.0]
  source: pyramid/6/0
obstacles:
- name: obstacle_0
  shape: !Sphere
    radius: 0.04186901667724109
  X_WO:
    translation: [0.7330574017145635, 0.11883663281693824, 0.04206901667724109]
    rotation: !Rpy
      deg: [0.0, -0.0, -137.1493862020121]
  mass: 0.12297784673364365
  fixed: false
  rgba: [0.18214396508688277, 0.18214396508688277, 0.2021439650868828, 1.0]
  source: ''
- name: obstacle_1
  shape: !Mesh
    path: ~/.cache/w2s_drake/library/v1_cone_2_0.obj
    scale: 1.0
  X_WO:
    translation: [0.4031697118974714, 0.3817760879272839, 0.0363334813128367]
    rotation: !Rpy
      deg: [-0.0818054614787374, -0.21745756767234808, 42.65335842015548]
  mass: 0.05
  fixed: false
  rgba: [0.12637706949105584, 0.12637706949105584, 0.14637706949105586, 1.0]
  source: cone/2/0
- name: obstacle_2
  shape:
    size: [0.03210643864481946, 0.08566707450996755, 0.08278435189876683]
  X_WO:
    translation: [0.5534620600077368, 0.24990034380827994, 0.04161798322116297]
    rotation: !Rpy
      deg: [0.010761440786051799, 0.06348854191872061, 11.322601556239471]
  mass: 0.09107817410471812
  fixed: false
  rgba: [0.2389723448350723, 0.2389723448350723, 0.2589723448350723, 1.0]
  source: ''
- name: obstacle_3
  shape: !Cylinder
    radius: 0.03286382981766653
    length: 0.07096621347178574
  X_WO:
    translation: [0.6623730280406693, -0.14234284718839166, 0.03307191361723863]
    rotation: !Rpy
      deg: [90.01305456382319, 0.006602751597619027, 42.85769381354383]
  mass: 0.09631586808788058
  fixed: false
  rgba: [0.1461868744445395, 0.1461868744445395, 0.16618687444453953, 1.0]
  source: ''
structure:
- name: box_wall_0
  shape:
    size: [0.015, 0.47975030754829806, 0.12437809806348811]
  X_WO:
    translation: [0.38713806655844396, 0.24431022715190798, 0.062189049031744055]
    rotation: !Rpy
      deg: [0.0, -0.0, 139.5666840304142]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: box_wall_1
  shape:
    size: [0.015, 0.47975030754829806, 0.06801762568745046]
  X_WO:
    translation: [0.781839017553463, -0.09200255231437632, 0.03400881284372523]
    rotation: !Rpy
      deg: [0.0, -0.0, 139.5666840304142]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: box_wall_2
  shape:
    size: [0.5035509872218064, 0.015, 0.07723524317109176]
  X_WO:
    translation: [0.43377870682183234, -0.10072114005194222, 0.03861762158554588]
    rotation: !Rpy
      deg: [0.0, -0.0, 139.5666840304142]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: box_wall_3
  shape:
    size: [0.5035509872218064, 0.015, 0.12605907227101287]
  X_WO:
    translation: [0.7351983772900746, 0.2530288148894739, 0.06302953613550644]
    rotation: !Rpy
      deg: [0.0, -0.0, 139.5666840304142]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
container:
  name: container
  shape: !Mesh
    path: ~/.cache/w2s_drake/library/v1_pan_2_0.obj
    scale: 1.0
  X_WO:
    translation: [0.5980561354948541, 0.07482309498161396, 0.017918768976220162]
    rotation: !Rpy
      deg: [0.06163517211625705, 0.03355267704666057, -9.747982284884968]
  mass: 0.14288804142657682
  fixed: false
  rgba: [0.2, 0.45, 0.85, 1.0]
  source: pan/2/0

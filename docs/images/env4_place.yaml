env_type: 4
seed: 0
task: place
table:
  size: [1.4, 1.6, 0.05]
  center_xy: [0.45, 0.0]
target:
  name: target
  shape: !Mesh {path: ~/.cache/w2s_drake/library/v1_pyramid_6_0.obj, scale: 1.0}
  X_WO:
    translation: [0.33479003452666556, -0.4108674033888325, 0.04502907984528713]
    rotation: !Rpy
      deg: [0.13325900809576158, 0.128416098508445, 73.07528929653166]
  mass: 0.05
  fixed: false
  rgba: [0.15, 0.75, 0.2, 1.0]
  source: pyramid/6/0
obstacles:
- name: obstacle_0
  shape: !Sphere {radius: 0.04186901667724109}
  X_WO:
    translation: [0.7330574016968175, 0.11883663281183995, 0.04206901667724109]
    rotation: !Rpy
      deg: [0.0, -0.0, -137.1493862020121]
  mass: 0.12297784673364365
  fixed: false
  rgba: [0.18214396508688277, 0.18214396508688277, 0.2021439650868828, 1.0]
  source: ''
- name: obstacle_1
  shape: !Mesh {path: ~/.cache/w2s_drake/library/v1_cone_2_0.obj, scale: 1.0}
  X_WO:
    translation: [0.4031697141996108, 0.38177610568375986, 0.036333476195633374]
    rotation: !Rpy
      deg: [-0.08180416290845649, -0.2174552684267546, 42.65335894023909]
  mass: 0.05
  fixed: false
  rgba: [0.12637706949105584, 0.12637706949105584, 0.14637706949105586, 1.0]
  source: cone/2/0
- name: obstacle_2
  shape: !Box
    size: [0.03210643864481946, 0.08566707450996755, 0.08278435189876683]
  X_WO:
    translation: [0.5534620599485024, 0.2499003439359631, 0.041617983223678316]
    rotation: !Rpy
      deg: [0.010761422954870717, 0.0634885986271993, 11.322601637878488]
  mass: 0.09107817410471812
  fixed: false
  rgba: [0.2389723448350723, 0.2389723448350723, 0.2589723448350723, 1.0]
  source: ''
- name: obstacle_3
  shape: !Cylinder {radius: 0.03286382981766653, length: 0.07096621347178574}
  X_WO:
    translation: [0.6623707541937385, -0.14234038105441138, 0.03307490491658342]
    rotation: !Rpy
      deg: [90.0178859250786, 0.006622237252519229, 42.857694322500976]
  mass: 0.09631586808788058
  fixed: false
  rgba: [0.1461868744445395, 0.1461868744445395, 0.16618687444453953, 1.0]
  source: ''
structure:
- name: box_wall_0
  shape: !Box
    size: [0.015, 0.4797503074503754, 0.12437809806348811]
  X_WO:
    translation: [0.3871380665957114, 0.2443102271201535, 0.062189049031744055]
    rotation: !Rpy
      deg: [0.0, -0.0, 139.5666840304142]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: box_wall_1
  shape: !Box
    size: [0.015, 0.4797503074503754, 0.06801762568745046]
  X_WO:
    translation: [0.7818390175161956, -0.09200255228262183, 0.03400881284372523]
    rotation: !Rpy
      deg: [0.0, -0.0, 139.5666840304142]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: box_wall_2
  shape: !Box
    size: [0.5035509871238837, 0.015, 0.07723524317109176]
  X_WO:
    translation: [0.4337787068535868, -0.10072114001467473, 0.03861762158554588]
    rotation: !Rpy
      deg: [0.0, -0.0, 139.5666840304142]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: box_wall_3
  shape: !Box
    size: [0.5035509871238837, 0.015, 0.12605907227101287]
  X_WO:
    translation: [0.7351983772583202, 0.2530288148522064, 0.06302953613550644]
    rotation: !Rpy
      deg: [0.0, -0.0, 139.5666840304142]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
container:
  name: container
  shape: !Mesh {path: ~/.cache/w2s_drake/library/v1_pan_2_0.obj, scale: 1.0}
  X_WO:
    translation: [0.598056135739236, 0.07482309472898552, 0.017918769666877218]
    rotation: !Rpy
      deg: [0.061635561315902955, 0.03355272160245853, -9.74798217477262]
  mass: 0.14288805816516464
  fixed: false
  rgba: [0.2, 0.45, 0.85, 1.0]
  source: pan/2/0

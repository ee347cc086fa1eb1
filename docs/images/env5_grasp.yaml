env_type: 5
seed: 0
task: grasp
table:
  size: [1.4, 1.6, 0.05]
  center_xy: [0.45, 0.0]
target:
  name: target
  shape: !Mesh
    path: /root/.cache/w2s_drake/library/v1_sphere_1_0.obj
    scale: 1.0
  X_WO:
    translation: [0.537248705267723, 0.021548468317654144, 0.1496077750744743]
    rotation: !Rpy
      deg: [-1.0915663666782789e-11, 6.288681767210978e-12, 126.67283256767993]
  mass: 0.05
  fixed: false
  rgba: [0.15, 0.75, 0.2, 1.0]
  source: sphere/1/0
obstacles:
- name: obstacle_0
  shape: !Mesh
    path: /root/.cache/w2s_drake/library/v1_dumbbell_6_0.obj
    scale: 1.0
  X_WO:
    translation: [0.5675812358515117, -0.03125324872129486, 0.02768820120095687]
    rotation: !Rpy
      deg: [-7.712090883622972e-05, 1.100082205449464e-06, -110.50423029769517]
  mass: 0.07806125255803396
  fixed: false
  rgba: [0.17442632975969605, 0.17442632975969605, 0.19442632975969606, 1.0]
  source: dumbbell/6/0
- name: obstacle_1
  shape:
    size: [0.04258959976910224, 0.0633075937223524, 0.10895052784167755]
  X_WO:
    translation: [0.5703225583229296, -0.09581163151121089, 0.1786974214828891]
    rotation: !Rpy
      deg: [0.0646121706780689, -0.027222017099758734, -167.40238051701746]
  mass: 0.11750292981815506
  fixed: false
  rgba: [0.21595174417169197, 0.21595174417169197, 0.23595174417169198, 1.0]
  source: ''
- name: obstacle_2
  shape: !Sphere
    radius: 0.030220651183372665
  X_WO:
    translation: [0.5027983630029264, -0.17701263200309636, 0.15439703625784695]
    rotation: !Rpy
      deg: [0.0, -0.0, 116.26635993102235]
  mass: 0.05
  fixed: false
  rgba: [0.19660012994901935, 0.19660012994901935, 0.21660012994901937, 1.0]
  source: ''
structure:
- name: shelf_board
  shape:
    size: [0.20718844146200985, 0.40842847226995305, 0.02]
  X_WO:
    translation: [0.5158711789138922, -0.029853021833766914, 0.11397638507447429]
    rotation: !Rpy
      deg: [0.0, -0.0, 21.295027047811857]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: shelf_top
  shape:
    size: [0.20718844146200985, 0.40842847226995305, 0.02]
  X_WO:
    translation: [0.5158711789138922, -0.029853021833766914, 0.3621680925855084]
    rotation: !Rpy
      deg: [0.0, -0.0, 21.295027047811857]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: shelf_side_0
  shape:
    size: [0.20718844146200985, 0.02, 0.3721680925855084]
  X_WO:
    translation: [0.4380749169026377, 0.1697352558279428, 0.1860840462927542]
    rotation: !Rpy
      deg: [0.0, -0.0, 21.295027047811857]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: shelf_side_1
  shape:
    size: [0.20718844146200985, 0.02, 0.3721680925855084]
  X_WO:
    translation: [0.5936674409251467, -0.22944129949547662, 0.1860840462927542]
    rotation: !Rpy
      deg: [0.0, -0.0, 21.295027047811857]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''

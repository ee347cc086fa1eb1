env_type: 5
seed: 0
task: place
table:
  size: [1.4, 1.6, 0.05]
  center_xy: [0.45, 0.0]
target:
  name: target
  shape: !Mesh
    path: /root/.cache/w2s_drake/library/v1_u_profile_5_0.obj
    scale: 1.0
  X_WO:
    translation: [0.2983746969140748, -0.42846741497879864, 0.017659995807455916]
    rotation: !Rpy
      deg: [-0.10404856383260355, -0.04512968040593817, 31.288997950038993]
  mass: 0.09154656549068127
  fixed: false
  rgba: [0.15, 0.75, 0.2, 1.0]
  source: u_profile/5/0
obstacles:
- name: obstacle_0
  shape: !Cylinder
    radius: 0.02734141110916685
    length: 0.05707681154966543
  X_WO:
    translation: [0.4960849928374619, 0.2134086537797759, 0.15560696759883685]
    rotation: !Rpy
      deg: [0.05153284494955216, -0.0009588242221722046, 82.08035232376648]
  mass: 0.053618099770276775
  fixed: false
  rgba: [0.1858310596238284, 0.1858310596238284, 0.20583105962382842, 1.0]
  source: ''
- name: obstacle_1
  shape: !Sphere
    radius: 0.028848537927529557
  X_WO:
    translation: [0.39206309552918145, 0.1913634338738672, 0.15589251569342696]
    rotation: !Rpy
      deg: [7.092636939663642e-13, -8.295922825236885e-13, 49.47655555712545]
  mass: 0.05
  fixed: false
  rgba: [0.17734481615479752, 0.17734481615479752, 0.19734481615479754, 1.0]
  source: ''
- name: obstacle_2
  shape:
    size: [0.0892981030517929, 0.03507202407944732, 0.06305902653717427]
  X_WO:
    translation: [0.2568777704446104, 0.41229593576393825, 0.14504186019398857]
    rotation: !Rpy
      deg: [90.38694627376442, -0.32031964203979924, -155.89417639177066]
  mass: 0.07899694881967712
  fixed: false
  rgba: [0.1293447551488624, 0.1293447551488624, 0.14934475514886242, 1.0]
  source: ''
structure:
- name: shelf_board
  shape:
    size: [0.3444436740151151, 0.49342024116641836, 0.02]
  X_WO:
    translation: [0.3777667350341362, 0.31166128147793337, 0.1168439777658974]
    rotation: !Rpy
      deg: [0.0, -0.0, 55.96218117637354]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: shelf_top
  shape:
    size: [0.3444436740151151, 0.49342024116641836, 0.02]
  X_WO:
    translation: [0.3777667350341362, 0.31166128147793337, 0.5848294325983034]
    rotation: !Rpy
      deg: [0.0, -0.0, 55.96218117637354]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: shelf_side_0
  shape:
    size: [0.3444436740151151, 0.02, 0.5948294325983035]
  X_WO:
    translation: [0.16503919852792145, 0.45535220402296706, 0.2974147162991517]
    rotation: !Rpy
      deg: [0.0, -0.0, 55.96218117637354]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: shelf_side_1
  shape:
    size: [0.3444436740151151, 0.02, 0.5948294325983035]
  X_WO:
    translation: [0.590494271540351, 0.1679703589328997, 0.2974147162991517]
    rotation: !Rpy
      deg: [0.0, -0.0, 55.96218117637354]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
- name: shelf_back
  shape:
    size: [0.02, 0.5334202411664184, 0.5948294325983035]
  X_WO:
    translation: [0.47976358583215384, 0.46266273945001984, 0.2974147162991517]
    rotation: !Rpy
      deg: [0.0, -0.0, 55.96218117637354]
  mass: 1.0
  fixed: true
  rgba: [0.82, 0.78, 0.7, 1.0]
  source: ''
container:
  name: container
  shape: !Mesh
    path: /root/.cache/w2s_drake/library/v1_round_bin_0_0.obj
    scale: 1.0
  X_WO:
    translation: [0.4096504037313679, 0.3483375373320206, 0.18647019811517307]
    rotation: !Rpy
      deg: [0.0319342520858524, 0.06099574239013429, -144.63127483258833]
  mass: 0.23842395410397463
  fixed: false
  rgba: [0.2, 0.45, 0.85, 1.0]
  source: round_bin/0/0

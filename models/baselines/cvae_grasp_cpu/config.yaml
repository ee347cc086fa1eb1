task: grasp
network:
  preset: cpu
  target_points: 512
  obstacle_points: 1024
  target_sa1:
    centres: 64
    radius_m: 0.03
    neighbours: 16
    widths: [32, 32, 64]
  target_sa2:
    centres: 16
    radius_m: 0.08
    neighbours: 16
    widths: [64, 64, 128]
  obstacle_sa1:
    centres: 128
    radius_m: 0.05
    neighbours: 16
    widths: [32, 32, 64]
  obstacle_sa2:
    centres: 32
    radius_m: 0.15
    neighbours: 16
    widths: [64, 64, 128]
  scene_width: 64
  hidden: 128
  latent: 4
  prior: conditional
  limit_margin_rad: 0.1
  min_std: 0.01
  position_scale_m: 0.1
epochs: 210
sa_init: models/affordance/grasp_cpu
freeze_sa: true
batch_scenes: 8
lr: 0.001
beta: 1.0
seed: 0
max_scenes: 96
coverage_samples: 32
data: [~/w2s_data/rollouts_grasp_train]
val_data: [~/w2s_data/rollouts_grasp_val]
num_threads: 1
device: cpu

task: grasp
role: skill
network:
  preset: cpu
  num_points: 256
  sa1:
    centres: 128
    radius_m: 0.03
    neighbours: 16
    widths: [32, 32, 64]
  sa2:
    centres: 32
    radius_m: 0.08
    neighbours: 16
    widths: [64, 64, 128]
  global_widths: [128, 512]
  pooled_widths: []
  hidden: 128
  position_scale_m: 0.1
  action: ee
loss:
  alpha: 1.0
  beta: 0.001
  pos_weight: 10.0
epochs: 12
batch_episodes: 8
chunk_len: 8
lr: 0.0001
seed: 0
val_fraction: 0.1
data: [~/w2s_data/grasp_train_bands_v2]
val_data: [~/w2s_data/oracle_val_grasp_bands_v2]
num_threads: 2
device: cpu

task: grasp
skill: models/skills/grasp_cpu
scenes: 100
starts_per_scene: 20
away_per_scene: 4
env_types: [1, 2, 3, 4, 5, 6]
split: val
seed: 1
out: ~/w2s_data/rollouts_grasp_bands_v2_val
sampler:
  margin_m: 0.02
  beyond: 0.5
  min_target_pixels: 40
  min_elevation_rad: -0.17453292519943295
  limit_margin_rad: 0.1
  max_tries_per_start: 60
observation:
  views: 3
  distance_m: 0.5
  elevation_deg: 50.0
  azimuth_spread_deg: 60.0
  retries: 8
  target_points: 512
  obstacle_points: 1024
executor:
  backend: ray
  workers: 2
  max_retries: 2
gripper_logit_offset: 1.0
skill_weights_sha256: bd25b0f1821bfb3d82dfe07416ffad3a61a3c38cdb30efd486644c0d0cf0be98
worker_fn: w2s_drake.affordance.rollouts:rollout_scene_outcome

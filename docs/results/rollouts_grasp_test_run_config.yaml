task: grasp
skill: models/skills/grasp_cpu
scenes: 24
starts_per_scene: 10
away_per_scene: 2
env_types: [1, 2, 3, 4, 5, 6]
split: test
seed: 2
out: ~/w2s_data/rollouts_grasp_test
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
skill_weights_sha256: a4abb1a434356bf8fc608620aba2e03964789db3d9d37d916f11964e9aa30779
worker_fn: w2s_drake.affordance.rollouts:rollout_scene_outcome

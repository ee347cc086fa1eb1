task: grasp
episodes: 1000
seed: 3
split: train
out: ~/w2s_data/grasp_train_bands_v2
shard_size: 50
executor:
  backend: ray
  workers: 2
  max_retries: 2
episode_fn: w2s_drake.oracles.oracle_episode:run_unvalidated_oracle_episode
approach_bands:
  horizontal: 1.0
  oblique: 1.0
  top: 1.0
rollouts: ''
rollout_scenes: 0
env_types: []

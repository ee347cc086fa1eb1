task: place
episodes: 1000
seed: 0
split: train
out: ~/w2s_data/place_train
shard_size: 50
executor:
  backend: ray
  workers: 2
  max_retries: 2
episode_fn: w2s_drake.skills.oracle_rollout:run_oracle_episode

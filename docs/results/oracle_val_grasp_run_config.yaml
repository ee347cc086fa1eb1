task: grasp
episodes: 200
seed: 1
split: val
out: ~/w2s_data/oracle_val_grasp_v8
shard_size: 50
executor:
  backend: ray
  workers: 2
  max_retries: 2
episode_fn: w2s_drake.skills.oracle_rollout:run_oracle_episode

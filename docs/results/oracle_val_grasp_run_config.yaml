task: grasp
episodes: 200
seed: 1
split: val
out: /work/main/data/oracle_val_grasp_v6
shard_size: 50
executor:
  backend: serial
  workers: 1
  max_retries: 2
episode_fn: w2s_drake.skills.oracle_rollout:run_oracle_episode

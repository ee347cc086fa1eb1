task: grasp
checkpoint: /root/w2s_data/skills/grasp_cpu_bands_v2_e20
weights: last
episodes: 50
seed: 1
split: val
gripper_logit_offset: 1.0
oracle: false
out: /root/w2s_data/eval/grasp_bands_v2_e20last_val_off1
executor:
  backend: ray
  workers: 2
  max_retries: 2
episode_fn: w2s_drake.evaluation.skill_evaluation:run_eval_item
approach_band: all

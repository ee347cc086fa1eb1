task: grasp
checkpoint: /root/w2s_data/skills/grasp_cpu_bands_v2
weights: best
episodes: 200
seed: 0
split: test
gripper_logit_offset: 1.0
oracle: true
out: /root/w2s_data/eval/grasp_bands_v2_test_open
executor:
  backend: ray
  workers: 2
  max_retries: 2
episode_fn: w2s_drake.evaluation.skill_evaluation:run_eval_item
approach_band: ''

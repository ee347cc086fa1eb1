task: grasp
checkpoint: ~/w2s_data/skills/grasp_cpu_v3
weights: best
episodes: 200
seed: 0
split: test
oracle: true
out: ~/w2s_data/eval/grasp_cpu_v3
executor:
  backend: ray
  workers: 2
  max_retries: 2
episode_fn: w2s_drake.evaluation.skill_evaluation:run_eval_item

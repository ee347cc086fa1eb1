# A deployed grasp episode: `w2s run --scenario diagrams/pipeline_grasp.yaml`.
# Read with Drake's yaml_load_typed into w2s_drake.pipeline.PipelineScenario; a field
# left out keeps its default (the dataclass's comments say what each one means).

# The scene: generated (env type 1-6, seed, object split) and kept only where the
# oracle completes the grasp; or give scene_file: a YAML written by `w2s scene`.
env_type: 3
seed: 0
split: test
episode_seed: 0
pipeline:
  task: grasp
  skill: models/skills/grasp_cpu
  affordance: models/affordance/grasp_cpu
  # affordance: the method (sampler's starts, then the start-configuration program);
  # naive: the sampler's first start, the baseline.
  chooser: affordance
  starts: 3
  # false: plan against the perceived geometry (voxel boxes of the observed clouds).
  privileged_geometry: false
  perceived:
    voxel_m: 0.03
  optimiser:
    margin_m: 0.02
    gaze_cone_rad: 0.35
    max_iterations: 15
  planner:
    clearance: 0.01
    time_limit: 1.0

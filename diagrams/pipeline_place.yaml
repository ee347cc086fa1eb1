# A deployed place episode: `w2s run --scenario diagrams/pipeline_place.yaml`.
# Read with Drake's yaml_load_typed into w2s_drake.pipeline.PipelineScenario; a field
# left out keeps its default (the dataclass's comments say what each one means).

# The scene: generated (env type 1-6, seed, object split) and kept only where the
# place oracle's check (oracles/place_scene_check.py) carries the held object into
# the container; the held object is then in the hand at the grasp that check
# validated, from the observation on. Or give scene_file: a YAML written by
# `w2s scene --task place` (the check then runs on it).
env_type: 1
seed: 0
split: test
episode_seed: 0
pipeline:
  task: place
  skill: models/skills/place_cpu
  # No place affordance model is trained yet: give one and chooser: affordance.
  affordance: models/affordance/place_cpu
  # naive: the sampler's first start that the planner reaches, the baseline.
  chooser: naive
  starts: 3
  # false: plan against the perceived geometry (voxel boxes of the observed clouds,
  # the container as the box of its observed points, the held object carried).
  privileged_geometry: false
  perceived:
    voxel_m: 0.03
  planner:
    clearance: 0.01
    time_limit: 1.0

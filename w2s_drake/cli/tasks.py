"""The task names the verbs' parsers offer: scenes.spec.TASKS and
datasets.episode.TASKS, copied so that building the parser imports neither numpy
nor Drake (``w2s --help`` stays fast; tests/test_cli_startup.py keeps them equal)."""

TASKS = ("grasp", "place")

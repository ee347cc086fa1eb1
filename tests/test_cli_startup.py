"""``w2s --help`` and argument errors come before any heavy import: building the
parser imports neither torch nor Drake (each verb imports what it needs in its run),
nor does ``import w2s_drake`` (its public API loads on first use), and the parser's
copies of library constants are the library's."""

import subprocess
import sys
import time

HEAVY = ("torch", "pydrake", "ray", "trimesh", "numpy")

CHECK = (
    "import sys\n"
    "from w2s_drake.cli.main import build_parser\n"
    "build_parser()\n"
    f"heavy = {HEAVY!r}\n"
    "print(sorted(m for m in heavy if m in sys.modules))\n"
)

# `w2s --help` run as the console script runs it; prints what it imported after
# argparse exits.
HELP = (
    "import atexit, sys\n"
    f"heavy = {HEAVY!r}\n"
    "atexit.register(lambda: print(sorted(m for m in heavy if m in sys.modules)))\n"
    "from w2s_drake.cli.main import main\n"
    "sys.exit(main(sys.argv[1:]))\n"
)


def _python(code: str, *args: str) -> tuple[subprocess.CompletedProcess, float]:
    t0 = time.perf_counter()
    out = subprocess.run(
        [sys.executable, "-c", code, *args], capture_output=True, text=True
    )
    return out, time.perf_counter() - t0


def test_building_the_parser_imports_no_heavy_module():
    out, _ = _python(CHECK)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"


def test_help_and_argument_errors_import_no_heavy_module():
    # The wall times are printed (pytest -s), not asserted: this machine is shared.
    for args, code in ((["--help"], 0), (["scene", "--help"], 0), (["scene", "-x"], 2)):
        out, wall_s = _python(HELP, *args)
        print(f"w2s {' '.join(args)}: {wall_s:.2f} s")
        assert out.returncode == code, out.stderr
        assert out.stdout.strip().splitlines()[-1] == "[]"


def test_importing_the_package_and_its_api_names_is_light():
    code = (
        "import sys, w2s_drake\n"
        "assert 'generate_scene' in dir(w2s_drake)\n"
        f"print(sorted(m for m in {HEAVY!r} if m in sys.modules))\n"
    )
    out, _ = _python(code)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"


def test_the_parsers_constants_are_the_librarys():
    from w2s_drake.cli import plan, tasks, training_options
    from w2s_drake.datasets import episode
    from w2s_drake.learning.policy_network import PRESET_NAMES
    from w2s_drake.planning.planner_config import SMOOTHING, PlannerConfig
    from w2s_drake.robot.panda import FINGER_MAX
    from w2s_drake.scenes.spec import TASKS

    assert plan.SMOOTHING == SMOOTHING
    assert plan.MAX_FINGER_WIDTH == 2 * FINGER_MAX
    assert plan.MAX_ITERATIONS == PlannerConfig().max_iterations
    assert training_options.PRESET_NAMES == PRESET_NAMES
    assert tasks.TASKS == TASKS == episode.TASKS


def test_the_api_loads_its_torch_names_on_first_use():
    # `w2s scene` imports w2s_drake.api: the scene, station and oracle names need
    # no torch; the learnt models' and the pipeline's load it when first used.
    code = (
        "import sys\n"
        "import w2s_drake.api as api\n"
        "before = 'torch' in sys.modules\n"
        "model = api.AffordanceModel\n"
        "print(before, 'torch' in sys.modules, model.__module__)\n"
    )
    out, _ = _python(code)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == [
        "False",
        "True",
        "w2s_drake.affordance.affordance_model",
    ]

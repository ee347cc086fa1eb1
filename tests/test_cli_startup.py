"""``w2s --help`` and argument errors come before any heavy import: building the
parser imports neither torch nor Drake (each verb imports what it needs in its run),
and the parser's copies of library constants are the library's."""

import subprocess
import sys

CHECK = (
    "import sys\n"
    "from w2s_drake.cli.main import build_parser\n"
    "build_parser()\n"
    "heavy = ('torch', 'pydrake', 'ray', 'trimesh')\n"
    "print(sorted(m for m in heavy if m in sys.modules))\n"
)


def test_building_the_parser_imports_no_heavy_module():
    out = subprocess.run(
        [sys.executable, "-c", CHECK], capture_output=True, text=True, check=True
    )
    assert out.stdout.strip() == "[]"


def test_the_parsers_constants_are_the_librarys():
    from w2s_drake.cli import plan, scene, train_skill
    from w2s_drake.learning.policy_network import PRESET_NAMES
    from w2s_drake.planning.planner_config import SMOOTHING
    from w2s_drake.robot.panda import FINGER_MAX
    from w2s_drake.scenes.spec import TASKS

    assert plan.SMOOTHING == SMOOTHING
    assert plan.MAX_FINGER_WIDTH == 2 * FINGER_MAX
    assert train_skill.PRESET_NAMES == PRESET_NAMES
    assert scene.TASKS == TASKS

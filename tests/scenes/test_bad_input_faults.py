"""Fault injection for bad input: every malformed scene or planner file is a
one-line error (exit 2) naming the field or the YAML line, never a traceback."""

from pathlib import Path

import pytest

from w2s_drake.cli.main import main

GOOD = """\
env_type: 1
seed: 0
task: grasp
target:
  name: target
  shape: !Box {size: [0.05, 0.05, 0.12]}
  X_WO: {translation: [0.55, 0.0, 0.06]}
obstacles:
- name: can
  shape: !Cylinder {radius: 0.04, length: 0.15}
  X_WO: {translation: [0.5, 0.2, 0.075], rotation: !Rpy {deg: [0, 0, 30]}}
"""
CAN = "- name: can\n"

# (scene text, what the one line must say)
BAD_SCENES = {
    "unparseable": ("env_type: [1\n", "not valid YAML"),
    "scanner": ('task: "grasp\n', "not valid YAML"),
    "empty": ("", "empty"),
    "comments-only": ("# nothing here\n", "empty"),
    "nan-rotation": (
        GOOD.replace("deg: [0, 0, 30]", "deg: [.nan, 0, 30]"),
        "obstacles[0].X_WO.rotation",
    ),
    "rgba": (GOOD.replace(CAN, CAN + "  rgba: [2, 0, 0, 1]\n"), "obstacles[0].rgba"),
    "inf-mass": (GOOD.replace(CAN, CAN + "  mass: .inf\n"), "obstacles[0].mass"),
    "nan-box": (GOOD.replace("[0.05, 0.05, 0.12]", "[.nan, 0.05, 0.12]"), "size"),
    "inf-box": (GOOD.replace("[0.05, 0.05, 0.12]", "[.inf, 0.05, 0.12]"), "size"),
    "string-in-pose": (
        GOOD.replace("[0.55, 0.0, 0.06]", "[a, 0.0, 0.06]"),
        "target.X_WO.translation",
    ),
    "no-X_WO": (
        GOOD.replace("  X_WO: {translation: [0.55, 0.0, 0.06]}\n", ""),
        "target.X_WO: missing",
    ),
    "no-target": (
        GOOD.replace(GOOD[GOOD.index("target:") : GOOD.index("obs")], ""),
        "target.X_WO: missing",
    ),
    "unknown-key": (GOOD.replace("seed: 0", "sed: 0"), "sed"),
    "nan-mesh-scale": (
        GOOD.replace(
            "!Box {size: [0.05, 0.05, 0.12]}", "!Mesh {path: MESH, scale: .nan}"
        ),
        "target.shape.scale",
    ),
}


def _scene(tmp_path: Path, text: str) -> Path:
    mesh = tmp_path / "cube.obj"
    mesh.write_text(
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"
    )
    path = tmp_path / "scene.yaml"
    path.write_text(text.replace("MESH", str(mesh)))
    return path


def _one_line_error(capsys, verb: str) -> str:
    captured = capsys.readouterr()
    lines = (captured.err + captured.out).strip().splitlines()
    assert len(lines) == 1, lines
    assert lines[0].startswith(f"w2s {verb}: error: "), lines
    return lines[0]


@pytest.mark.parametrize("name", sorted(BAD_SCENES))
def test_w2s_scene_names_the_bad_field(tmp_path, capsys, name):
    text, message = BAD_SCENES[name]
    path = _scene(tmp_path, text)
    assert main(["scene", "--in", str(path)]) == 2
    line = _one_line_error(capsys, "scene")
    assert message in line and str(path) in line


@pytest.mark.parametrize("name", ["unparseable", "empty", "nan-box", "string-in-pose"])
def test_w2s_plan_names_the_bad_scene_field(tmp_path, capsys, name):
    text, message = BAD_SCENES[name]
    path = _scene(tmp_path, text)
    argv = ["plan", "--scene", str(path), "--start=home", "--goal=home"]
    assert main(argv) == 2
    assert message in _one_line_error(capsys, "plan")


@pytest.mark.parametrize(
    "text, message",
    [
        ("time_limit: -1\n", "PlannerConfig.time_limit: must be positive"),
        ("clearance: .nan\n", "PlannerConfig.clearance"),
        ("time_limt: 1\n", "time_limt"),
        ("time_limit: soon\n", "PlannerConfig.time_limit"),
        ("", "empty"),
        ("time_limit: [1\n", "not valid YAML"),
    ],
    ids=["negative", "nan", "unknown-key", "string", "empty", "unparseable"],
)
def test_w2s_plan_validates_its_config_file(tmp_path, capsys, text, message):
    scene = _scene(tmp_path, GOOD)
    config = tmp_path / "planner.yaml"
    config.write_text(text)
    argv = ["plan", "--scene", str(scene), "--start=home", "--goal=home"]
    assert main([*argv, "--config", str(config)]) == 2
    line = _one_line_error(capsys, "plan")
    assert message in line and str(config) in line


def test_a_fixed_object_of_mass_0_is_valid(tmp_path, capsys):
    text = GOOD.replace(CAN, CAN + "  mass: 0\n  fixed: true\n")
    assert main(["scene", "--in", str(_scene(tmp_path, text)), "--validate"]) == 0
    assert "valid            True" in capsys.readouterr().out


def test_scene_out_pointing_at_a_directory_is_one_line(tmp_path, capsys):
    path = _scene(tmp_path, GOOD)
    assert main(["scene", "--in", str(path), "--out", str(tmp_path)]) == 2
    assert "is a directory" in _one_line_error(capsys, "scene")

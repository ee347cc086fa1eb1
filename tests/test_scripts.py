"""The examples in scripts/ (not scripts/tools/) use the public API alone and run:
each is run as a user runs it, in a subprocess, from a scratch directory."""

import ast
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "scripts").glob("*.py"))


def _run(script: str, *args: str, cwd: Path) -> str:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), *sys.path]))
    out = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / script), *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        env=env,
        timeout=1800,
    )
    assert out.returncode == 0, out.stderr[-3000:]
    return out.stdout


def test_the_examples_import_only_the_public_api():
    assert len(EXAMPLES) >= 4
    for path in EXAMPLES:
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module:
                assert not node.module.startswith("w2s_drake"), (path.name, node.module)
            if isinstance(node, ast.Import):
                for alias in node.names:
                    assert alias.name == "w2s_drake" or not alias.name.startswith(
                        "w2s_drake"
                    ), (path.name, alias.name)


@pytest.mark.slow
def test_simulate_station(tmp_path):
    out = _run("simulate_station.py", cwd=tmp_path)
    assert "joint error after 1 s" in out and "wrist camera:" in out


@pytest.mark.slow
def test_choose_start(tmp_path):
    out = _run("choose_start.py", "3", "0", cwd=tmp_path)
    assert "sampler: " in out and ("chosen: score" in out or "no start:" in out)


@pytest.mark.slow
def test_run_pipeline(tmp_path):
    video = tmp_path / "pipeline.mp4"
    out = _run(
        "run_pipeline.py",
        str(ROOT / "diagrams" / "pipeline_grasp.yaml"),
        str(video),
        cwd=tmp_path,
    )
    assert '"success"' in out and video.stat().st_size > 0


@pytest.mark.slow
def test_oracle_and_skill(tmp_path):
    video = tmp_path / "learnt.mp4"
    out = _run("oracle_and_skill.py", "--video", str(video), cwd=tmp_path)
    assert "oracle: success" in out and "learnt: " in out
    assert video.stat().st_size > 0

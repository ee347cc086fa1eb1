"""scripts/tools/rollout_label_check.py: the flags become the plant and execution
configs, label changes are counted against a reference, scenes are cached."""

import argparse
import importlib.util
import os
import subprocess
from pathlib import Path

import pytest

from w2s_drake.evaluation.station_demo import StationDemoConfig, demo_scene
from w2s_drake.scenes import spec as sp

SCRIPT = (
    Path(__file__).resolve().parents[2] / "scripts" / "tools" / "rollout_label_check.py"
)
spec = importlib.util.spec_from_file_location("rollout_label_check", SCRIPT)
tool = importlib.util.module_from_spec(spec)
spec.loader.exec_module(tool)


def flags(**kw) -> argparse.Namespace:
    base = {
        "time_step": None,
        "contact_approximation": None,
        "contact_model": None,
        "sap_near_rigid_threshold": None,
        "live_output_ports": False,
        "gripper_s": None,
        "gripper_speed": None,
        "gripper_stop_speed": None,
    }
    return argparse.Namespace(**{**base, **kw})


def test_flags_change_only_what_they_name():
    default = tool.plant_config(flags())
    assert (default.time_step, default.discrete_contact_approximation) == (2e-3, "sap")
    plant = tool.plant_config(flags(time_step=4e-3, live_output_ports=True))
    assert plant.time_step == 4e-3 and not plant.use_sampled_output_ports
    assert plant.contact_model == default.contact_model
    execution = tool.execution_config(flags(gripper_stop_speed=0.01))
    assert execution.gripper_stop_speed == 0.01 and execution.gripper_s == 1.8
    with pytest.raises(SystemExit, match="time-step"):
        tool.plant_config(flags(time_step=0.0))
    with pytest.raises(SystemExit, match="gripper_stop_speed"):
        tool.execution_config(flags(gripper_stop_speed=-1.0))


def row(k, success=False, reason="timeout", steps=240):
    return {
        "scene": 0,
        "k": k,
        "success": success,
        "failure_reason": reason,
        "steps": steps,
    }


def test_label_changes_are_counted_against_the_reference():
    reference = [row(0), row(1, True, "", 40), row(2, False, "collision: x", 15)]
    same = tool.label_changes([dict(r) for r in reference], reference)
    assert (same["labels"], same["steps"], same["differing"]) == (0, 0, [])
    now = [row(0), row(1, False, "object not held after the lift", 40), row(2, steps=9)]
    now[2]["failure_reason"] = "collision: x"
    changes = tool.label_changes(now, reference)
    assert (changes["labels"], changes["steps"], changes["rollouts"]) == (1, 1, 3)
    assert [d["k"] for d in changes["differing"]] == [1, 2]
    with pytest.raises(ValueError, match="different rollouts"):
        tool.label_changes(now[:2], reference)


def _fake_generator(monkeypatch):
    """The demo scene as every validated scene; the seeds asked for, in order."""
    scene = demo_scene(StationDemoConfig())
    calls = []

    def generate(item):
        calls.append(item.seed)
        return scene

    monkeypatch.setattr(tool.rollouts, "validated_scene", generate)
    return scene, calls


def test_the_scene_cache_generates_once_and_reads_back_the_scene(tmp_path, monkeypatch):
    scene, calls = _fake_generator(monkeypatch)
    cached = tool.cached_validated_scene(tmp_path)
    item = argparse.Namespace(env_type=1, split="train", seed=7)
    first, second = cached(item), cached(item)
    assert calls == [7] and first is scene
    assert sp.scene_to_yaml(second) == sp.scene_to_yaml(scene)
    assert len(list(tmp_path.iterdir())) == 1


def test_a_check_waits_on_another_checks_lock_and_takes_over_a_dead_one(
    tmp_path, monkeypatch
):
    scene, calls = _fake_generator(monkeypatch)
    monkeypatch.setattr(tool.time, "sleep", lambda s: writes.pop()())
    cached = tool.cached_validated_scene(tmp_path)
    item = argparse.Namespace(env_type=1, split="train", seed=7)
    path = tmp_path / "grasp_env1_train_seed7.yaml"
    lock = path.with_suffix(".lock")
    # A live lock (this process): no generation here, the other check's scene read.
    lock.write_text(str(os.getpid()))
    writes = [lambda: path.write_text(sp.scene_to_yaml(scene))]
    assert sp.scene_to_yaml(cached(item)) == sp.scene_to_yaml(scene)
    assert calls == [] and lock.exists()
    # A dead process's lock is taken over: generated here, the lock removed.
    path.unlink()
    dead = subprocess.Popen(["true"])
    dead.wait()
    lock.write_text(str(dead.pid))
    writes = [lambda: None]
    assert cached(item) is scene
    assert calls == [7] and not lock.exists() and path.is_file()

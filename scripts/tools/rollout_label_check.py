"""The rollout label check: a fixed set of affordance rollouts, run serially in this
process with given physics settings, their labels and CPU cost written as JSON and
compared with another run's (docs/affordance.md, "Rollout speed").

The set: ``run_rollout_scene`` on scenes 0 and 1 of a grasp rollout run with seed
20222 (env types 1 and 2), 6 starts each, no camera-away negatives, the shipped
grasp skill. A setting keeps the labels when every rollout's success, failure
reason and steps are the same as the reference's. CPU seconds are the process's
(time.process_time) over the rollouts alone, so they compare on a loaded machine.

Run: ``python scripts/tools/rollout_label_check.py --out /tmp/ref.json``, then e.g.
``... --time-step 3e-3 --out /tmp/dt3.json --compare /tmp/ref.json``; for an
allocator, set LD_PRELOAD on the command (scripts/tools/with_jemalloc.sh).
"""

import argparse
import dataclasses as dc
import json
import os
import sys
import time
from pathlib import Path

import numpy as np
from pydrake.multibody.plant import MultibodyPlantConfig

from w2s_drake.affordance import rollouts
from w2s_drake.affordance.rollout_run import (
    RolloutRunConfig,
    check_skill,
    parse_env_types,
    scene_specs,
)
from w2s_drake.affordance.rollouts import run_rollout_scene
from w2s_drake.scenes import spec as sp
from w2s_drake.scenes.scene_file import scene_from_yaml
from w2s_drake.skills.skill_execution import ExecutionConfig
from w2s_drake.station.station import StationConfig

LABEL_KEYS = ("success", "failure_reason", "steps")


def plant_config(args: argparse.Namespace) -> MultibodyPlantConfig:
    """The station's plant config with the flags' changes."""
    plant = StationConfig().plant
    if args.time_step is not None:
        if not args.time_step > 0:
            raise SystemExit(f"--time-step {args.time_step}: must be > 0 s")
        plant.time_step = args.time_step
    if args.contact_approximation is not None:
        plant.discrete_contact_approximation = args.contact_approximation
    if args.contact_model is not None:
        plant.contact_model = args.contact_model
    if args.sap_near_rigid_threshold is not None:
        plant.sap_near_rigid_threshold = args.sap_near_rigid_threshold
    if args.live_output_ports:
        plant.use_sampled_output_ports = False
    return plant


def execution_config(args: argparse.Namespace) -> ExecutionConfig:
    """The grasp skill's execution timing with the flags' changes."""
    changes = {
        name: value
        for name in ("gripper_s", "gripper_speed", "gripper_stop_speed")
        if (value := getattr(args, name)) is not None
    }
    try:
        return ExecutionConfig(task="grasp", **changes)
    except (TypeError, ValueError) as e:
        raise SystemExit(f"execution settings: {e}") from None


def cached_validated_scene(cache: Path):
    """rollouts.validated_scene through a directory of scene YAML files (written
    atomically, so parallel checks may share it): a scene's generation and oracle
    check cost about a third of a check's CPU and do not depend on the rollouts'
    settings. The reference check without a cache shows the labels the same.
    Checks started together generate each scene once: the first takes a lock file
    (holding its pid), the others sleep until the scene is there, or generate it
    themselves if the lock's process ended without it."""
    generate = rollouts.validated_scene

    def validated_scene(spec) -> sp.SceneSpec:
        path = cache / f"grasp_env{spec.env_type}_{spec.split}_seed{spec.seed}.yaml"
        lock = path.with_suffix(".lock")
        while not path.is_file():
            try:
                fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
            except FileExistsError:
                if not _alive(lock):
                    lock.unlink(missing_ok=True)
                time.sleep(2.0)
                continue
            os.write(fd, str(os.getpid()).encode())
            os.close(fd)
            try:
                scene = generate(spec)
                tmp = path.with_suffix(f".{os.getpid()}.tmp")
                tmp.write_text(sp.scene_to_yaml(scene))
                tmp.replace(path)
                return scene
            finally:
                lock.unlink(missing_ok=True)
        return scene_from_yaml(path.read_text())

    return validated_scene


def _alive(lock: Path) -> bool:
    """Whether the process named in a lock file still runs (an empty lock: being
    written, so alive)."""
    try:
        text = lock.read_text()
    except FileNotFoundError:
        return False
    if not text:
        return True
    try:
        os.kill(int(text), 0)
    except (ProcessLookupError, ValueError):
        return False
    except PermissionError:
        pass
    return True


def rollout_labels(records) -> list[dict]:
    """One dict per simulated rollout (scene index, start k, its labels)."""
    rows = []
    for record in records:
        for k in range(len(record.success)):
            if record.looking_away[k]:
                continue
            rows.append(
                {
                    "scene": int(record.index),
                    "k": k,
                    "success": bool(record.success[k]),
                    "failure_reason": str(record.failure_reason[k]),
                    "steps": int(record.steps[k]),
                }
            )
    return rows


def label_changes(rows: list[dict], reference: list[dict]) -> dict:
    """How the rollouts' labels differ from the reference's: counts of rollouts
    whose success or failure reason changed (``labels``) and whose steps changed
    (``steps``), and each differing rollout."""
    ref = {(r["scene"], r["k"]): r for r in reference}
    keys = {(r["scene"], r["k"]) for r in rows}
    if keys != set(ref):
        raise ValueError(
            f"the runs hold different rollouts: {sorted(keys ^ set(ref))} "
            "(compare runs of the same scenes and starts)"
        )
    diffs = []
    for r in rows:
        old = ref[(r["scene"], r["k"])]
        changed = [k for k in LABEL_KEYS if r[k] != old[k]]
        if changed:
            diffs.append({"scene": r["scene"], "k": r["k"], "was": old, "now": r})
    return {
        "labels": sum(
            any(d["now"][k] != d["was"][k] for k in ("success", "failure_reason"))
            for d in diffs
        ),
        "steps": sum(d["now"]["steps"] != d["was"]["steps"] for d in diffs),
        "rollouts": len(rows),
        "differing": diffs,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, type=Path, help="JSON written")
    parser.add_argument("--compare", type=Path, help="a reference run's JSON")
    parser.add_argument("--skill", default="models/skills/grasp_cpu")
    parser.add_argument("--seed", type=int, default=20222, help="the run's seed")
    parser.add_argument("--scenes", type=int, default=2)
    parser.add_argument("--starts", type=int, default=6, help="starts per scene")
    parser.add_argument("--env-types", default="1-6")
    parser.add_argument(
        "--scene-cache", type=Path, help="a directory of the scenes' YAML (reused)"
    )
    parser.add_argument("--time-step", type=float, help="plant time step, s")
    parser.add_argument("--contact-approximation", choices=("sap", "similar", "lagged"))
    parser.add_argument(
        "--contact-model", choices=("point", "hydroelastic_with_fallback")
    )
    parser.add_argument("--sap-near-rigid-threshold", type=float)
    parser.add_argument(
        "--live-output-ports",
        action="store_true",
        help="the plant's output ports live, not sampled",
    )
    parser.add_argument("--gripper-s", type=float, help="gripper phase, s")
    parser.add_argument("--gripper-speed", type=float, help="closing speed, m/s")
    parser.add_argument(
        "--gripper-stop-speed",
        type=float,
        help="end the close when the fingers move slower than this, m/s",
    )
    parser.add_argument(
        "--weld-obstacles",
        action="store_true",
        help="weld the free obstacles at rest (StationConfig.weld_obstacles)",
    )
    parser.add_argument(
        "--first-scene",
        type=int,
        default=0,
        help="skip the scenes below this index (e.g. --scenes 6 --first-scene 2: "
        "scenes 2-5, env types 3-6)",
    )
    args = parser.parse_args()
    reference = None
    if args.compare is not None:
        if not args.compare.is_file():
            raise SystemExit(f"--compare {args.compare}: no such file")
        reference = json.loads(args.compare.read_text())["rollouts"]
    plant, execution = plant_config(args), execution_config(args)
    config = check_skill(
        RolloutRunConfig(
            task="grasp",
            skill=args.skill,
            scenes=args.scenes,
            starts_per_scene=args.starts,
            away_per_scene=0,
            env_types=parse_env_types(args.env_types),
            seed=args.seed,
            out=str(args.out.parent),
        )
    )
    if args.scene_cache is not None:
        args.scene_cache.mkdir(parents=True, exist_ok=True)
        # The tool's own process only: run_rollout_scene looks the name up here.
        rollouts.validated_scene = cached_validated_scene(args.scene_cache)
    load_before = os.getloadavg()
    records, cpu_s = [], 0.0
    specs = scene_specs(config)[args.first_scene :]
    if not specs:
        raise SystemExit(f"--first-scene {args.first_scene}: no scene left")
    for spec in specs:
        record = run_rollout_scene(
            spec, plant=plant, execution=execution, weld_obstacles=args.weld_obstacles
        )
        cpu_s += record.timings["rollouts_cpu_s"]
        records.append(record)
        print(f"scene {spec.index}: {record.timings}", file=sys.stderr)
        # Written after every scene (``complete`` false until the last), so a check
        # cut short still reports the scenes it ran.
        complete = len(records) == len(specs)
        result = _result(args, plant, execution, records, cpu_s, load_before)
        result["complete"] = complete
        if reference is not None and complete:
            result["changes"] = label_changes(result["rollouts"], reference)
        args.out.write_text(json.dumps(result, indent=1))
    summary = {k: result[k] for k in ("cpu_s_per_rollout", "load_average_1min")}
    if reference is not None:
        summary.update({k: result["changes"][k] for k in ("labels", "steps")})
    print(json.dumps(summary))


def _result(args, plant, execution, records, cpu_s, load_before) -> dict:
    """The JSON written: the settings, the CPU cost, every rollout's labels."""
    rows = rollout_labels(records)
    return {
        "command": " ".join(sys.argv),
        "ld_preload": os.environ.get("LD_PRELOAD", ""),
        "date_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "load_average_1min": [load_before[0], os.getloadavg()[0]],
        "plant": {f: getattr(plant, f) for f in _PLANT_FIELDS},
        "execution": dc.asdict(execution),
        "weld_obstacles": args.weld_obstacles,
        "rollouts_cpu_s": cpu_s,
        "cpu_s_per_rollout": cpu_s / len(rows),
        "scene_cpu_s": [r.timings.get("generate_cpu_s") for r in records],
        "build_cpu_s": [r.timings.get("build_cpu_s") for r in records],
        "env_types": [int(r.env_type) for r in records],
        "cpu_s_per_rollout_by_scene": [
            r.timings["rollouts_cpu_s"] / int((~np.asarray(r.looking_away)).sum())
            for r in records
        ],
        "rollouts": rows,
    }


_PLANT_FIELDS = (
    "time_step",
    "discrete_contact_approximation",
    "contact_model",
    "sap_near_rigid_threshold",
    "use_sampled_output_ports",
)

if __name__ == "__main__":
    main()

"""CPU time of preparing a demo dataset's BC samples vs reading them from the cache.

    python scripts/tools/bench_sample_cache.py data/demos/grasp_train_bands_v2 \
        --shards 2 --preset cpu

Takes the first ``--shards`` shards of the dataset (a temporary dataset of links to
them: nothing is written beside the data), prepares their samples without a cache,
then with an empty cache (prepare and write), then from it (hashing the shards and
reading the entries), checks the three agree, and prints the CPU time of each
(time.process_time of this process; with ``--workers`` > 1 also the workers'). The
cache is a temporary directory, removed afterwards.
"""

import argparse
import json
import resource
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

from w2s_drake.datasets.manifest import MANIFEST
from w2s_drake.learning import sample_cache as sc
from w2s_drake.learning.pointnet2 import SamplingIndices
from w2s_drake.learning.policy_network import policy_preset


def _subset(root: Path, shards: int, out: Path) -> Path:
    """A dataset in ``out`` of links to the first ``shards`` shards of ``root``."""
    manifest = json.loads((root / MANIFEST).read_text())
    manifest["shards"] = manifest["shards"][:shards]
    manifest["failed"] = []
    out.mkdir()
    for entry in manifest["shards"]:
        (out / entry["file"]).symlink_to((root / entry["file"]).resolve())
    (out / MANIFEST).write_text(json.dumps(manifest))
    return out


def _cpu_s() -> float:
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + children.ru_utime + children.ru_stime


def _same(a, b) -> bool:
    fields = ("points", "empty", "actions", "joint_actions", "gripper")
    return len(a) == len(b) and all(
        x.object_key == y.object_key
        and all(np.array_equal(getattr(x, f), getattr(y, f)) for f in fields)
        and all(
            np.array_equal(getattr(x.sampling, f), getattr(y.sampling, f))
            for f in SamplingIndices.FIELDS
        )
        for x, y in zip(a, b, strict=True)
    )


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("dataset", type=Path)
    p.add_argument("--shards", type=int, default=2)
    p.add_argument("--preset", default="cpu")
    p.add_argument("--workers", type=int, default=1)
    p.add_argument("--threads", type=int, default=1, help="torch threads")
    args = p.parse_args()
    torch.set_num_threads(args.threads)
    network = policy_preset(args.preset)
    with tempfile.TemporaryDirectory() as tmp:
        data = _subset(args.dataset, args.shards, Path(tmp) / "data")
        cache = sc.SampleCache(Path(tmp) / "cache")
        rows, results = {}, {}
        for name, use in (("prepare", None), ("miss", cache), ("hit", cache)):
            cpu, wall = _cpu_s(), time.perf_counter()
            results[name] = sc.dataset_samples(
                [str(data)], "grasp", network, cache=use, workers=args.workers
            )
            rows[name] = (_cpu_s() - cpu, time.perf_counter() - wall)
        demos = len(results["hit"])
        steps = sum(s.num_steps for s in results["hit"])
        size = sum(f.stat().st_size for f in cache.root.glob("*.npz"))
        same = _same(results["prepare"], results["miss"]) and _same(
            results["prepare"], results["hit"]
        )
    print(
        f"{demos} demos ({steps} steps, {args.shards} shards), preset "
        f"{args.preset}, workers {args.workers}; cache {size / 1e6:.1f} MB; "
        f"identical: {same}"
    )
    for name, (cpu, wall) in rows.items():
        print(f"  {name:8s} CPU {cpu:7.2f} s  wall {wall:7.2f} s")
    print(f"  speed-up of a hit (CPU): {rows['prepare'][0] / rows['hit'][0]:.0f}x")


if __name__ == "__main__":
    main()

"""A demo dataset rewritten in the shards' current storage (demo_dataset: clouds to
CLOUD_DECIMALS decimals, everything else gzip), with a new manifest.

Datasets recorded before the shards were compressed take about three times the
bytes; packing one is what makes a long recording small enough to keep in the
repository between sessions (data/README.md). The packed copy holds the same demos
and failed attempts under the same manifest (shard files and indices unchanged),
so ``w2s demos`` with the same settings resumes it and a training reads it as the
original. The scenes the demos record name mesh paths under the home directory
from ``~``, as scene_to_yaml now writes them.
"""

import dataclasses as dc
import json
import shutil
from pathlib import Path

from tqdm import tqdm

from w2s_drake.datasets.demo_dataset import (
    MANIFEST,
    DatasetLayoutError,
    DemoDataset,
    file_sha256,
    write_shard,
)
from w2s_drake.datasets.demo_run import RUN_CONFIG
from w2s_drake.fileio import atomic_write, atomic_write_json, home_as_tilde


def _portable(record):
    # Recorded before scene_to_yaml wrote mesh paths from ~: the same scene, read
    # back on any machine (library meshes missing there are rebuilt from source).
    return dc.replace(record, scene_yaml=home_as_tilde(record.scene_yaml))


def pack_demos(src: Path, dst: Path, *, progress: bool = True) -> dict:
    """Writes the packed copy of the dataset ``src`` into ``dst``.

    Every shard is written atomically and the manifest last, so an interrupted
    pack leaves no manifest and running it again starts over (packing takes about
    2 s per 50-demo shard).

    Returns:
        ``shards``, ``demos``, ``bytes_before``, ``bytes_after``.

    Raises:
        DatasetLayoutError: ``src`` is not a readable demo dataset, or ``dst``
            holds a manifest (a finished pack or another dataset).
    """
    src, dst = Path(src), Path(dst)
    if src.resolve() == dst.resolve():
        raise ValueError(f"{src}: packing in place is not supported; give a new --out")
    ds = DemoDataset(src)
    if (dst / MANIFEST).exists():
        raise DatasetLayoutError(f"{dst}: already holds a {MANIFEST}; nothing done")
    dst.mkdir(parents=True, exist_ok=True)
    manifest = json.loads(json.dumps(ds.manifest))
    before = after = demos = 0
    for entry in tqdm(manifest["shards"], desc="packing", disable=not progress):
        before += (src / entry["file"]).stat().st_size
        records = [_portable(ds.load(i)) for i in entry["indices"]]
        path = dst / entry["file"]
        atomic_write(path, lambda tmp, r=records: write_shard(tmp, ds.task, r))
        entry["bytes"] = path.stat().st_size
        entry["sha256"] = file_sha256(path)
        after += entry["bytes"]
        demos += len(records)
    if (src / RUN_CONFIG).exists():
        shutil.copyfile(src / RUN_CONFIG, dst / RUN_CONFIG)
    atomic_write_json(dst / MANIFEST, manifest)
    DemoDataset(dst).check_layout()
    return {
        "shards": len(manifest["shards"]),
        "demos": demos,
        "bytes_before": before,
        "bytes_after": after,
    }

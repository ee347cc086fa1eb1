"""Moves the long jobs' datasets between a working directory and the repository's
data/ (data/README.md): ``save`` copies what a dataset has finished, ``restore``
copies the committed ones back so that their jobs resume. Demo datasets
(``w2s demos``) and rollout datasets (``w2s rollouts``) alike.

    python scripts/tools/job_data.py save ~/w2s_data/grasp_train_bands_v2 \
        --to data/demos
    python scripts/tools/job_data.py restore data/demos --to ~/w2s_data

Only what a manifest lists is copied (the manifest, run_config.yaml and the listed
shards, each checked against the manifest's size and SHA-256), never a writer's lock
or a shard a running job has not listed yet, so ``save`` is safe while the job runs.
A dataset already at the destination is refreshed by ``save`` (new shards copied,
the manifest replaced last) and left alone by ``restore`` (a job there may be ahead).
"""

import argparse
import json
import shutil
import sys
from pathlib import Path

from w2s_drake.datasets.demo_dataset import MANIFEST, file_sha256
from w2s_drake.datasets.demo_run import RUN_CONFIG
from w2s_drake.datasets.rollout_dataset import FORMAT as ROLLOUTS

# The home directory written as ~ (a run's --out): the run's identity does not
# include it, so a resumed run accepts it.
from w2s_drake.fileio import atomic_write_text, home_as_tilde


def _listed(src: Path) -> tuple[str, list[dict]]:
    """The manifest's text and the files it lists: a demo dataset's shards (with
    their SHA-256) or a rollout dataset's scene files (``w2s rollouts``: written
    once, atomically, and never changed, so no checksum is kept for them)."""
    text = (src / MANIFEST).read_text()
    manifest = json.loads(text)
    if manifest.get("format") == ROLLOUTS:
        return text, manifest["scenes"]
    return text, manifest["shards"]


def copy_dataset(src: Path, dst: Path) -> int:
    """Copies the listed shards of ``src`` missing or different in ``dst``, then
    run_config.yaml and the manifest (as read before the shards were copied);
    returns the number of shards copied."""
    if not (src / MANIFEST).is_file():
        raise ValueError(f"{src}: no {MANIFEST} (not a dataset directory)")
    text, shards = _listed(src)
    dst.mkdir(parents=True, exist_ok=True)
    copied = 0
    for entry in shards:
        have = dst / entry["file"]
        if have.is_file() and (
            file_sha256(have) == entry["sha256"]
            if "sha256" in entry
            else have.stat().st_size == (src / entry["file"]).stat().st_size
        ):
            continue
        have.parent.mkdir(parents=True, exist_ok=True)
        tmp = have.with_name(f".{have.name}.tmp")
        shutil.copyfile(src / entry["file"], tmp)
        if "sha256" in entry and file_sha256(tmp) != entry["sha256"]:
            tmp.unlink()
            raise ValueError(
                f"{src / entry['file']}: its SHA-256 is not the manifest's"
            )
        tmp.replace(have)
        copied += 1
    if (src / RUN_CONFIG).is_file():
        atomic_write_text(
            dst / RUN_CONFIG, home_as_tilde((src / RUN_CONFIG).read_text())
        )
    atomic_write_text(dst / MANIFEST, home_as_tilde(text))
    return copied


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("action", choices=["save", "restore"])
    parser.add_argument(
        "paths", nargs="+", type=Path, help="datasets (save) or folders (restore)"
    )
    parser.add_argument("--to", type=Path, required=True, help="destination folder")
    args = parser.parse_args()
    report = {}
    try:
        if args.action == "save":
            for src in args.paths:
                report[src.name] = copy_dataset(src, args.to / src.name)
        else:
            for folder in args.paths:
                for src in sorted(p for p in folder.iterdir() if p.is_dir()):
                    if (args.to / src.name / MANIFEST).exists():
                        report[src.name] = "kept (already there)"
                    else:
                        report[src.name] = copy_dataset(src, args.to / src.name)
    except (OSError, ValueError) as e:
        print(f"job_data: {e}", file=sys.stderr)
        return 2
    print(json.dumps(report, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Sizes of the held object and the container in place episodes, by outcome.

Rebuilds each episode's setup (held object, grasp, container, start; no rollout) from
a demo run's seeds and writes one CSV row per episode with the held object's size as
it hangs below the hand and the container's inner span and depth. Used to find
what the place oracle's failures have in common on the *train* run (never on
test episodes); it found the pans' cavity measured about the wrong centre.

    python scripts/tools/place_pairs.py --run ~/w2s_data/place_train --successes 200 \
        --out docs/results/place_pairs_train.csv
"""

import argparse
import csv
import dataclasses as dc
from pathlib import Path

import numpy as np
import trimesh
from pydrake.math import RigidTransform
from tqdm import tqdm

from w2s_drake.datasets.demo_dataset import read_manifest
from w2s_drake.datasets.demo_run import episode_seed
from w2s_drake.datasets.episode import EpisodeSpec
from w2s_drake.fileio import atomic_write
from w2s_drake.oracles.episode_setup import RolloutConfig
from w2s_drake.oracles.place_episode import _place_scene
from w2s_drake.scenes.decomposition import DecompositionConfig
from w2s_drake.station.outcome import ContainerGeometry


@dc.dataclass(frozen=True)
class PairSizes:
    """The held object as it hangs below the hand, and the container it goes into, m."""

    # Vertical extent of the held object.
    held_height: float
    # Longest side of the held object's oriented bounding box.
    held_length: float
    # Largest horizontal distance of the held object's points from their centre.
    held_radius: float
    # Narrowest inner span of the container (2 x the smaller inner half-width).
    inner_span: float
    # Rim above the container's floor.
    depth: float
    # Distance of the cavity's centre from the container frame's origin.
    centre_offset: float


def pair_sizes(
    X_WO: RigidTransform, held_points: np.ndarray, geometry: ContainerGeometry
) -> PairSizes:
    """The sizes that say whether a held object at X_WO fits ``geometry``."""
    p_W = held_points @ X_WO.rotation().matrix().T + X_WO.translation()
    centre_xy = (p_W[:, :2].max(axis=0) + p_W[:, :2].min(axis=0)) / 2
    box = trimesh.PointCloud(held_points).bounding_box_oriented
    return PairSizes(
        held_height=float(np.ptp(p_W[:, 2])),
        held_length=float(np.max(box.primitive.extents)),
        held_radius=float(np.linalg.norm(p_W[:, :2] - centre_xy, axis=1).max()),
        inner_span=2 * float(min(geometry.inner_half_xy)),
        depth=float(geometry.rim_z - geometry.floor_z),
        centre_offset=float(np.hypot(*geometry.centre_xy)),
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", required=True, help="place demo run directory")
    parser.add_argument("--successes", type=int, default=200)
    parser.add_argument("--out", required=True, help="CSV file")
    args = parser.parse_args()
    manifest = read_manifest(Path(args.run).expanduser())
    if manifest is None:
        raise SystemExit(f"{args.run}: not a demo dataset (no manifest.json)")
    config = manifest["config"]
    if config["task"] != "place":
        raise SystemExit(f"{args.run}: a {config['task']} run, not a place run")
    failed = {f["index"]: f["reason"] for f in manifest["failed"]}
    succeeded = sorted(i for s in manifest["shards"] for i in s["indices"])
    rows = [(i, reason) for i, reason in sorted(failed.items())]
    rows += [(i, "") for i in succeeded[: args.successes]]
    fields = ["index", "reason", "pair", *(f.name for f in dc.fields(PairSizes))]

    def write(tmp: Path) -> None:
        with open(tmp, "w", newline="") as f:
            writer = csv.writer(f)
            writer.writerow(fields)
            for index, reason in tqdm(rows, unit="episode"):
                spec = EpisodeSpec(
                    task="place",
                    index=index,
                    seed=episode_seed(config["seed"], index),
                    split=config["split"],
                )
                rng = np.random.default_rng([spec.seed, 0x9A])
                setup = _place_scene(rng, spec, RolloutConfig(), DecompositionConfig())
                _, held, box, X_WE0, _, _, geometry, X_GO, held_points = setup
                sizes = pair_sizes(X_WE0 @ X_GO, held_points, geometry)
                writer.writerow(
                    [index, reason, f"{held.source}->{box.source}", *dc.astuple(sizes)]
                )

    atomic_write(Path(args.out), write)


if __name__ == "__main__":
    main()

"""Convex decomposition of meshes with coacd, in a subprocess, cached on disk.

Drake collides a Mesh as its convex hull, so a non-convex object (a mug, a bowl) is
registered as several ``Convex`` pieces. coacd finds them; it runs in a child process
with a timeout because it can abort or hang its process. Results are cached by the
content hash of the repaired mesh and the coacd parameters::

    <cache_dir>/meshes/<key>/visual.obj      repaired mesh with vertex normals
    <cache_dir>/meshes/<key>/piece_000.obj   convex pieces (collision)
    <cache_dir>/meshes/<key>/info.json       volume, piece count, decomposition time
    <cache_dir>/files/<file key>.json        source file + scale -> <key> (fast path)

The cache directory is ``DecompositionConfig.cache_dir``, else ``$W2S_DRAKE_CACHE``,
else ``~/.cache/w2s_drake``.

coacd aborts on a few meshes (SIGABRT, "unexpected code path was hit": some
ring_stack instances). After a crash it is retried with another seed; after a second
crash, unless ``DecompositionConfig.fallback`` is off, the mesh is decomposed with the
FALLBACKS settings in turn (manifold preprocessing forced, then off, then coarser
settings), and as a last resort collided as its convex hull. A timeout (a loaded
machine, or a mesh coacd is slow on) goes to the mesh's convex hull when the mesh
fills at least ``HULL_SOLIDITY`` of it, else to the coarser settings with the same
time, and if those time out too to the convex hull: a decomposition always ends. The
entry records which fallback was used (``info.json`` "fallback",
``PreparedMesh.fallback``), so a prepared mesh never fails at scene time; with
``DecompositionConfig.fallback`` off an entry with a fallback is not used. Delete an
entry to decompose it afresh.

A fallback after a crash is cached (coacd crashes the same way again). One that a
timeout led to (coacd's run, or a fallback run, timed out: the machine was loaded)
is provisional (``PreparedMesh.provisional``): never written to the cache, it lives
in a private temporary folder of the process that took it, which reuses it for the
rest of its life (a mesh keeps one shape within a run; a call with a longer timeout
tries again), and the next process decomposes the mesh again. Entries that earlier
versions wrote after a timeout (``info.json`` "timed_out_s") are not used either.
"""

from __future__ import annotations

import atexit
import dataclasses as dc
import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import trimesh

from w2s_drake.fileio import atomic_write_json
from w2s_drake.scenes import spec as sp
from w2s_drake.scenes.mesh import (
    MeshError,
    RepairReport,
    load_mesh,
    mesh_hash,
    write_obj,
)

# After a timeout, a mesh that fills at least this fraction of its convex hull
# collides as the hull (coacd would give little more).
HULL_SOLIDITY = 0.9


class DecompositionError(MeshError):
    """coacd crashed, timed out or produced no usable convex pieces."""


class DecompositionTimeoutError(DecompositionError):
    """coacd ran past DecompositionConfig.timeout_s (a loaded machine, or a mesh it
    is slow on): unlike a crash, another run may succeed."""


def default_timeout_s() -> float:
    """$W2S_DECOMPOSITION_TIMEOUT (s) if set and positive, else 120."""
    try:
        value = float(os.environ.get("W2S_DECOMPOSITION_TIMEOUT", "120"))
    except ValueError:
        value = 120.0
    return value if value > 0 else 120.0


@dc.dataclass(frozen=True)
class DecompositionConfig:
    """coacd parameters (small budgets: objects are small and simple) and the cache."""

    # Concavity threshold; lower gives more, tighter pieces.
    threshold: float = 0.05
    # Upper bound on the number of convex pieces.
    max_convex_hull: int = 12
    # Voxel resolution of coacd's manifold preprocessing.
    preprocess_resolution: int = 30
    # Surface sampling resolution for the concavity metric.
    resolution: int = 500
    # Monte-Carlo tree search budget (coacd's defaults: 150 iterations, 20 nodes;
    # these take a third of the time on our small objects).
    mcts_iterations: int = 20
    mcts_nodes: int = 10
    # coacd's own seed (its search is randomised).
    seed: int = 0
    # Wall-clock limit of one coacd run, s: $W2S_DECOMPOSITION_TIMEOUT if set (the
    # CLI's --decomposition-timeout sets it, so that every part of a run and its
    # workers use the same), else 120.
    timeout_s: float = dc.field(default_factory=lambda: default_timeout_s())
    # Cache root; "" uses $W2S_DRAKE_CACHE or ~/.cache/w2s_drake.
    cache_dir: str = ""
    # The module run as the worker process (tests substitute a crashing one).
    worker_module: str = "w2s_drake.scenes.coacd_worker"
    # After coacd crashed twice or timed out: FALLBACKS, then the convex hull
    # (True), or raise DecompositionError (False). Not part of the cache key.
    fallback: bool = True
    # coacd's manifold preprocessing: "auto", "on" or "off".
    preprocess_mode: str = "auto"

    def coacd_params(self) -> dict:
        """Keyword arguments for coacd.run_coacd."""
        return dict(
            threshold=self.threshold,
            max_convex_hull=self.max_convex_hull,
            preprocess_resolution=self.preprocess_resolution,
            resolution=self.resolution,
            mcts_iterations=self.mcts_iterations,
            mcts_nodes=self.mcts_nodes,
            seed=self.seed,
            **(
                {}
                if self.preprocess_mode == "auto"
                else {"preprocess_mode": self.preprocess_mode}
            ),
        )

    def cache_root(self) -> Path:
        """The resolved cache directory."""
        root = self.cache_dir or os.environ.get("W2S_DRAKE_CACHE", "")
        return Path(root) if root else Path.home() / ".cache" / "w2s_drake"


@dc.dataclass(frozen=True)
class PreparedMesh:
    """A mesh ready for Drake: visual OBJ, convex collision pieces, mass data."""

    # Cache key (content hash of the repaired mesh and the coacd parameters).
    key: str
    # Repaired, scaled mesh with vertex normals, in the object frame O.
    visual_path: Path
    # Convex pieces in O, one OBJ each; register each as a Drake Convex.
    piece_paths: tuple[Path, ...]
    # Enclosed volume, m^3.
    volume: float
    # Whether coacd ran on a miss (False for a convex mesh: one piece, its hull).
    decomposed: bool
    # Seconds the decomposition took when it was computed (0 for convex meshes).
    decomposition_s: float
    # Empty, or what replaced coacd's decomposition after it crashed or timed out.
    fallback: str = ""
    # A fallback a timeout led to: not in the cache, kept by this process only.
    provisional: bool = False
    # What the repair did to the source file (mesh.RepairReport.steps), and what
    # the user should know (separate parts, ...); empty for prepare_mesh.
    repairs: tuple[str, ...] = ()
    warnings: tuple[str, ...] = ()


def prepare_mesh_shape(
    shape: sp.Mesh, *, config: DecompositionConfig | None = None, field: str = "mesh"
) -> PreparedMesh:
    """prepare_mesh_file for a scene spec's Mesh shape (its units and scales)."""
    return prepare_mesh_file(
        shape.path, scale=sp.mesh_scale(shape), config=config, field=field
    )


def prepare_mesh_file(
    path: str | Path,
    *,
    scale: float | Sequence[float] = 1.0,
    config: DecompositionConfig | None = None,
    field: str = "mesh",
) -> PreparedMesh:
    """Repairs, decomposes and caches a mesh file (a user's mesh or a library OBJ).

    Args:
        path: The mesh file (any format mesh.load_mesh reads).
        scale: Uniform scale, or one per axis, baked into the prepared outputs.
        config: coacd parameters and cache location.
        field: The spec field naming the mesh, used in error messages.

    Raises:
        MeshError: the file is missing, unreadable, degenerate or beyond repair.
        DecompositionError: coacd crashed or timed out and fallbacks are off.
    """
    config = config or DecompositionConfig()
    path = Path(path)
    if not path.is_file():
        raise MeshError(f"{field}: mesh file {str(path)!r} does not exist")
    if not isinstance(scale, (int, float)):
        scale = [float(v) for v in scale]
        if len(scale) != 3:
            raise MeshError(f"{field}: scale needs 1 or 3 factors, got {scale}")
    # Fast path: the same file bytes, scale and parameters were prepared before.
    file_key = _digest(path.read_bytes(), scale, config.coacd_params())
    index = config.cache_root() / "files" / f"{file_key}.json"
    if index.is_file():
        known = json.loads(index.read_text())
        prepared = _cached(config, known["key"])
        if prepared is not None:
            return dc.replace(
                prepared,
                repairs=tuple(known.get("repairs", ())),
                warnings=tuple(known.get("warnings", ())),
            )
    report = RepairReport()
    try:
        prepared = prepare_mesh(
            load_mesh(path, scale=scale, field=field, report=report), config=config
        )
    except DecompositionError as e:
        raise DecompositionError(f"{field}: {e}") from e
    atomic_write_json(
        index,
        {
            "key": prepared.key,
            "source": str(path),
            "scale": scale,
            "repairs": report.steps,
            "warnings": report.warnings,
        },
    )
    return dc.replace(
        prepared, repairs=tuple(report.steps), warnings=tuple(report.warnings)
    )


def prepare_mesh(
    mesh: trimesh.Trimesh, *, config: DecompositionConfig | None = None
) -> PreparedMesh:
    """Decomposes and caches an already repaired, watertight mesh (see load_mesh).

    Args:
        mesh: A watertight mesh in the object frame, m.
        config: coacd parameters and cache location.
    """
    config = config or DecompositionConfig()
    key = _digest(mesh_hash(mesh).encode(), 1.0, config.coacd_params())[:24]
    cached = _cached(config, key)
    if cached is not None:
        return cached
    crashed = _entry_dir(config, key).with_suffix(".crashed")
    start = time.perf_counter()
    fallback, timed_out = "", False
    if mesh.is_convex:
        pieces, decomposed = [mesh], False
    elif crashed.is_file():  # coacd crashed on this mesh before: do not wait again
        if not config.fallback:
            raise DecompositionError(crashed.read_text().strip())
        pieces, fallback, timed_out = _fall_back(
            mesh, config, crashed.read_text().strip(), timed_out=False
        )
        decomposed = True
    else:
        try:
            pieces = _run_coacd_retrying(mesh, config, crashed)
        except DecompositionError as e:
            if not config.fallback:
                raise
            pieces, fallback, timed_out = _fall_back(
                mesh, config, str(e), timed_out=isinstance(e, DecompositionTimeoutError)
            )
        decomposed = True
    seconds = time.perf_counter() - start if decomposed else 0.0
    return _store(config, key, mesh, pieces, seconds, decomposed, fallback, timed_out)


def adopt_decomposition(
    prepared: PreparedMesh,
    mesh: trimesh.Trimesh,
    X_NM: np.ndarray,
    *,
    config: DecompositionConfig | None = None,
) -> PreparedMesh:
    """The entry of ``mesh``, which is ``prepared``'s mesh moved rigidly by X_NM
    (4x4), made from ``prepared``'s pieces moved the same way: no second coacd run
    (a user's object turned onto a resting pose)."""
    config = config or DecompositionConfig()
    key = _digest(mesh_hash(mesh).encode(), 1.0, config.coacd_params())[:24]
    cached = _cached(config, key)
    if cached is not None:
        return cached
    pieces = [
        trimesh.load(p, force="mesh").apply_transform(X_NM)
        for p in prepared.piece_paths
    ]
    return _store(
        config,
        key,
        mesh,
        pieces,
        prepared.decomposition_s,
        prepared.decomposed,
        prepared.fallback,
        prepared.provisional,
    )


def _digest(data: bytes, scale: float, params: dict) -> str:
    h = hashlib.sha256(data)
    h.update(json.dumps({"scale": scale, **params}, sort_keys=True).encode())
    return h.hexdigest()


def _entry_dir(config: DecompositionConfig, key: str) -> Path:
    return config.cache_root() / "meshes" / key


def _cached(config: DecompositionConfig, key: str) -> PreparedMesh | None:
    """The cache's entry of ``key``, else the provisional one this process took."""
    return _load_entry(config, key) or _provisional_entry(config, key)


def _load_entry(config: DecompositionConfig, key: str) -> PreparedMesh | None:
    info = _read_info(_entry_dir(config, key), config)
    if info is None or "timed_out_s" in info or info.get("provisional"):
        # None, or a fallback after a timeout (written by earlier versions): the
        # mesh is decomposed again.
        return None
    return _entry_from(_entry_dir(config, key), key, info)


def _read_info(folder: Path, config: DecompositionConfig) -> dict | None:
    """The entry's info.json, if the entry is complete and the caller accepts it."""
    info_path = folder / "info.json"
    if not info_path.is_file():
        return None
    info = json.loads(info_path.read_text())
    pieces = [folder / f"piece_{i:03d}.obj" for i in range(info["pieces"])]
    if not all(p.is_file() for p in pieces):
        return None
    if info.get("fallback") and not config.fallback:
        return None  # made with a fallback the caller does not accept
    return info


def _entry_from(folder: Path, key: str, info: dict) -> PreparedMesh:
    return PreparedMesh(
        key=key,
        visual_path=folder / "visual.obj",
        piece_paths=tuple(folder / f"piece_{i:03d}.obj" for i in range(info["pieces"])),
        volume=float(info["volume"]),
        decomposed=bool(info["decomposed"]),
        decomposition_s=float(info["decomposition_s"]),
        fallback=str(info.get("fallback", "")),
        provisional=bool(info.get("provisional", False)),
    )


# The provisional entries this process took (a fallback a timeout led to):
# (cache root, key) -> (the timeout, the folder), in _PROVISIONAL_ROOT, never in the
# cache. Forked workers inherit both.
_PROVISIONAL: dict[tuple[str, str], tuple[float, Path]] = {}
_PROVISIONAL_ROOT: list[Path] = []


def _provisional_entry(config: DecompositionConfig, key: str) -> PreparedMesh | None:
    taken = _PROVISIONAL.get((str(config.cache_root()), key))
    if taken is None or config.timeout_s > taken[0]:
        return None  # none, or a call with more time: coacd may finish now
    info = _read_info(taken[1], config)
    return None if info is None else _entry_from(taken[1], key, info)


def _store(
    config, key, mesh, pieces, seconds, decomposed, fallback, provisional
) -> PreparedMesh:
    """The entry of ``key``: written to the cache, or, ``provisional``, to a
    private folder this process reuses (unless another process has written a
    lasting entry of the mesh meanwhile)."""
    if not provisional:
        _write_entry(config, key, mesh, pieces, seconds, decomposed, fallback)
        entry = _load_entry(config, key)
        assert entry is not None
        return entry
    lasting = _load_entry(config, key)
    if lasting is not None:
        return lasting
    if not _PROVISIONAL_ROOT:
        root = Path(tempfile.mkdtemp(prefix="w2s_provisional_meshes_"))
        atexit.register(shutil.rmtree, root, ignore_errors=True)
        _PROVISIONAL_ROOT.append(root)
    # A folder of its own: forked workers share the root.
    folder = Path(tempfile.mkdtemp(dir=_PROVISIONAL_ROOT[0], prefix=f"{key}."))
    info = _write_files(
        folder, mesh, pieces, seconds, decomposed, fallback, config.timeout_s
    )
    _PROVISIONAL[(str(config.cache_root()), key)] = (config.timeout_s, folder)
    return _entry_from(folder, key, info)


# What is tried, in order, after coacd crashed twice with the configured settings.
FALLBACKS = (
    ("forced manifold preprocessing", dict(preprocess_mode="on")),
    # The library's meshes are already watertight (mesh.repair_mesh): ring_stack
    # instances that abort with preprocessing decompose without it.
    ("no manifold preprocessing", dict(preprocess_mode="off")),
    (
        "coarser settings",
        dict(preprocess_mode="on", preprocess_resolution=50, threshold=0.1, seed=7),
    ),
)


def _fall_back(mesh, config: DecompositionConfig, error: str, *, timed_out: bool):
    """(pieces, what was used, whether a timeout led to it) after coacd failed with
    ``error``: after a crash the FALLBACKS settings in turn, else the mesh's convex
    hull; after a timeout (``timed_out``) the hull of a mesh that nearly fills it,
    else the coarser settings with the same time, else the hull."""
    hull = mesh.convex_hull
    solidity = mesh.volume / hull.volume if hull.volume > 0 else 0.0
    as_hull = f"convex hull (the mesh fills {solidity:.0%} of it) after: {error}"
    if timed_out:
        if solidity >= HULL_SOLIDITY:
            return [hull], as_hull, True
        name, changes = FALLBACKS[-1]
        try:
            pieces = _run_coacd(mesh, dc.replace(config, **changes))
        except DecompositionError as again:
            return [hull], f"{as_hull}; coacd {name}: {again}", True
        return pieces, f"coacd {name} ({len(pieces)} pieces) after: {error}", True
    # A fallback setting that timed out (rather than crashed) might have worked
    # with more time: what follows it is then provisional too.
    for name, changes in FALLBACKS:
        try:
            pieces = _run_coacd(mesh, dc.replace(config, **changes))
        except DecompositionError as e:
            timed_out = timed_out or isinstance(e, DecompositionTimeoutError)
            continue
        return (
            pieces,
            f"coacd {name} ({len(pieces)} pieces) after: {error}",
            timed_out,
        )
    return [hull], as_hull, timed_out


def _write_files(
    folder, mesh, pieces, seconds, decomposed, fallback, timed_out_s=None
) -> dict:
    """Writes an entry's files into ``folder``; returns its info.json. With
    ``timed_out_s`` (the timeout coacd ran past) the entry is provisional."""
    write_obj(mesh, folder / "visual.obj")
    for i, piece in enumerate(pieces):
        write_obj(piece, folder / f"piece_{i:03d}.obj")
    info = dict(
        pieces=len(pieces),
        volume=float(mesh.volume),
        decomposed=decomposed,
        decomposition_s=seconds,
        fallback=fallback,
        **(
            {}
            if timed_out_s is None
            else {"provisional": True, "timed_out_s": timed_out_s}
        ),
    )
    (folder / "info.json").write_text(json.dumps(info, indent=2))
    return info


def _write_entry(config, key, mesh, pieces, seconds, decomposed, fallback) -> None:
    """Writes a lasting entry into a temporary folder, then renames it into place."""
    folder = _entry_dir(config, key)
    folder.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=folder.parent, prefix=f".{key}."))
    try:
        _write_files(tmp, mesh, pieces, seconds, decomposed, fallback)
        if folder.is_dir():
            # A stale entry (incomplete, a timeout fallback of an earlier version,
            # or a fallback the caller refused and coacd has now replaced).
            shutil.rmtree(folder, ignore_errors=True)
        try:
            os.rename(tmp, folder)
        except OSError:
            pass  # Another process wrote the same entry first; theirs is identical.
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _run_coacd_retrying(mesh, config: DecompositionConfig, crashed: Path) -> list:
    """Runs coacd; after a crash, once more with another seed (its search is random).

    A second crash is remembered in ``crashed`` so later calls fail at once; timeouts
    are not remembered (a longer timeout may succeed).
    """
    try:
        return _run_coacd(mesh, config)
    except DecompositionTimeoutError:
        raise
    except DecompositionError:
        try:
            return _run_coacd(mesh, dc.replace(config, seed=config.seed + 1))
        except DecompositionError as again:
            if not isinstance(again, DecompositionTimeoutError):
                crashed.parent.mkdir(parents=True, exist_ok=True)
                crashed.write_text(f"{again} (twice, seeds {config.seed}, +1)\n")
            raise


def _run_coacd(mesh: trimesh.Trimesh, config: DecompositionConfig) -> list:
    """Runs the worker process on ``mesh``; returns its convex pieces as Trimeshes."""
    with tempfile.TemporaryDirectory(prefix="w2s_coacd_") as tmp:
        in_path, out_path = Path(tmp) / "in.obj", Path(tmp) / "out.npz"
        mesh.export(in_path)
        command = [sys.executable, "-m", config.worker_module, str(in_path)]
        command += [str(out_path), json.dumps(config.coacd_params())]
        # One thread: the decomposition shares the machine with simulation.
        env = dict(os.environ, OMP_NUM_THREADS="1")
        try:
            result = subprocess.run(
                command,
                capture_output=True,
                text=True,
                timeout=config.timeout_s,
                env=env,
            )
        except subprocess.TimeoutExpired:
            raise DecompositionTimeoutError(
                f"coacd timed out after {config.timeout_s:g} s on a mesh with "
                f"{len(mesh.faces)} faces; raise the timeout "
                "(--decomposition-timeout, DecompositionConfig.timeout_s) or "
                "simplify the mesh"
            ) from None
        if result.returncode != 0:
            if result.returncode < 0:
                how = f"was killed by {signal.Signals(-result.returncode).name}"
            else:
                how = f"exited with status {result.returncode}"
            tail = (result.stderr or "").strip().splitlines()[-1:] or [""]
            raise DecompositionError(f"coacd {how}: {tail[0]}".rstrip(": "))
        if not out_path.is_file():
            raise DecompositionError("coacd produced no output")
        with np.load(out_path) as npz:
            data = dict(npz)
    pieces = []
    for i in range(len(data) // 2):
        piece = trimesh.Trimesh(data[f"vertices_{i}"], data[f"faces_{i}"])
        if len(piece.vertices) >= 4 and piece.volume > 1e-12:
            pieces.append(piece.convex_hull)
    if not pieces:
        raise DecompositionError("coacd returned no convex pieces of positive volume")
    return pieces

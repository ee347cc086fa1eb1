"""A fallback that a coacd timeout led to is provisional (scenes/decomposition.py):
kept by the process that took it, never in the cache; a crash's fallback is cached.
coacd is replaced by a fake here (no real run)."""

import json

import pytest
import trimesh

from w2s_drake.scenes import decomposition as dec
from w2s_drake.scenes.mesh import load_mesh


@pytest.fixture
def coacd(monkeypatch):
    """A fake _run_coacd: ``coacd.outcome(config)`` is "timeout", "crash" or
    "ok" (two boxes); ``coacd.runs`` the preprocess modes it was run with."""

    class Fake:
        runs: list = []
        outcome = staticmethod(lambda config: "ok")

    def run(mesh, config):
        Fake.runs.append(config.preprocess_mode)
        outcome = Fake.outcome(config)
        if outcome == "timeout":
            raise dec.DecompositionTimeoutError("coacd timed out after 1 s")
        if outcome == "crash":
            raise dec.DecompositionError("coacd was killed by SIGABRT")
        return [
            trimesh.creation.box([0.02, 0.02, 0.02]),
            trimesh.creation.box([0.02, 0.02, 0.02]).apply_translation([0, 0, 0.03]),
        ]

    monkeypatch.setattr(dec, "_run_coacd", run)
    # This test's own record of the provisional entries taken "in this process".
    monkeypatch.setattr(dec, "_PROVISIONAL", {})
    return Fake


def _another_process(monkeypatch):
    """What a new process knows: the cache only."""
    monkeypatch.setattr(dec, "_PROVISIONAL", {})


def _config(tmp_path):
    return dec.DecompositionConfig(cache_dir=str(tmp_path / "cache"), timeout_s=1.0)


def test_a_timeout_fallback_is_kept_by_this_process_only(
    cup_obj, tmp_path, coacd, monkeypatch
):
    config = _config(tmp_path)
    coacd.outcome = lambda c: "timeout"
    # The cup fills little of its hull: the coarser settings (they time out too),
    # then the hull, provisional and not in the cache.
    hull = dec.prepare_mesh_file(cup_obj, config=config)
    assert hull.provisional and hull.fallback.startswith("convex hull")
    assert len(coacd.runs) == 2 and len(hull.piece_paths) == 1
    assert not (config.cache_root() / "meshes" / hull.key).exists()
    # This process reuses it (the same shape for the rest of the run) ...
    assert dec.prepare_mesh_file(cup_obj, config=config) == hull
    assert len(coacd.runs) == 2
    # ... the next decomposes the mesh again: coacd finishes now, and that entry
    # is a lasting one, which a third process reads without running coacd.
    _another_process(monkeypatch)
    coacd.outcome = lambda c: "ok"
    done = dec.prepare_mesh_file(cup_obj, config=config)
    assert not done.provisional and not done.fallback and len(done.piece_paths) == 2
    assert len(coacd.runs) == 3
    _another_process(monkeypatch)
    assert dec.prepare_mesh_file(cup_obj, config=config) == done
    assert len(coacd.runs) == 3


def test_a_crash_fallback_stays_cached(cup_obj, tmp_path, coacd, monkeypatch):
    config = _config(tmp_path)
    coacd.outcome = lambda c: "crash"
    # Two seeds, then the three FALLBACKS, then the hull: cached for good.
    hull = dec.prepare_mesh_file(cup_obj, config=config)
    assert not hull.provisional and "SIGABRT" in hull.fallback
    assert len(coacd.runs) == 5
    _another_process(monkeypatch)
    assert dec.prepare_mesh_file(cup_obj, config=config) == hull
    assert len(coacd.runs) == 5


def test_a_crash_then_a_timed_out_fallback_is_provisional(
    cup_obj, tmp_path, coacd, monkeypatch
):
    config = _config(tmp_path)
    # The configured settings crash, forced preprocessing times out, and no
    # preprocessing works: a result that depended on the time coacd had.
    coacd.outcome = lambda c: {"auto": "crash", "on": "timeout"}.get(
        c.preprocess_mode, "ok"
    )
    prepared = dec.prepare_mesh(load_mesh(cup_obj), config=config)
    assert prepared.fallback.startswith("coacd no manifold preprocessing")
    assert prepared.provisional and coacd.runs == ["auto", "auto", "on", "off"]
    # The next process skips the remembered crash, and forced preprocessing
    # finishes this time: the first fallback, cached.
    _another_process(monkeypatch)
    coacd.outcome = lambda c: "crash" if c.preprocess_mode == "auto" else "ok"
    again = dec.prepare_mesh(load_mesh(cup_obj), config=config)
    assert again.fallback.startswith("coacd forced manifold preprocessing")
    assert not again.provisional and coacd.runs[4:] == ["on"]


def test_an_earlier_versions_timeout_entry_is_not_used(
    cup_obj, tmp_path, coacd, monkeypatch
):
    config = _config(tmp_path)
    first = dec.prepare_mesh_file(cup_obj, config=config)
    # Marked as an earlier version marked its timeout fallbacks.
    info_path = first.visual_path.parent / "info.json"
    info = json.loads(info_path.read_text())
    info_path.write_text(json.dumps({**info, "timed_out_s": 1.0}))
    _another_process(monkeypatch)
    again = dec.prepare_mesh_file(cup_obj, config=config)
    assert len(coacd.runs) == 2 and not again.provisional
    assert "timed_out_s" not in json.loads(info_path.read_text())

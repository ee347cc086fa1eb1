"""Shared by every test folder: tests/ is importable, so helpers used by more than
one folder (w2s_test_*.py here) are written once. Every test's sample cache
(learning/sample_cache.py) is a temporary directory, never the user's."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))


@pytest.fixture(autouse=True, scope="session")
def _temporary_sample_cache(tmp_path_factory):
    """$W2S_DRAKE_SAMPLE_CACHE in a temporary directory for the whole session (also
    inherited by the subprocesses tests start)."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("W2S_DRAKE_SAMPLE_CACHE", str(tmp_path_factory.mktemp("samples")))
        yield

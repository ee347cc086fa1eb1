"""Place demonstrations in approach bands (oracles/place_bands.py)."""

import numpy as np
import pytest
from pydrake.math import RigidTransform

from w2s_drake.datasets.episode import APPROACH_BANDS, EpisodeSpec
from w2s_drake.oracles.approach_bands import approach_angle
from w2s_drake.oracles.place_bands import band_release_rotation


def test_release_orientations_of_a_band_lie_in_it():
    rng = np.random.default_rng(0)
    p_WK = np.array([0.55, -0.1, 0.04])
    for band, (lo, hi) in APPROACH_BANDS.items():
        angles = [
            approach_angle(RigidTransform(band_release_rotation(rng, p_WK, band), p_WK))
            for _ in range(100)
        ]
        assert all(lo <= a < hi for a in angles), band
        # They cover most of the band (the horizontal one up to 80 degrees: the
        # camera must still look down at the container).
        assert max(angles) - min(angles) > 0.5 * min(hi - lo, 30.0), band


@pytest.mark.slow
def test_a_horizontal_place_episode_carries_the_object_in_sideways():
    from w2s_drake.oracles.oracle_episode import run_oracle_episode

    spec = EpisodeSpec(task="place", index=0, seed=1, approach_band="horizontal")
    record = run_oracle_episode(spec)
    assert record.spec.approach_band == "horizontal"
    assert record.success, record.failure_reason
    # The hand keeps its start orientation, in the band, to the release.
    angles = [approach_angle(RigidTransform(X)) for X in record.X_WE[[0, -1]]]
    assert all(60.0 - 3.0 <= a < 100.0 for a in angles), angles

"""Shared fixtures: the paper's model-only setting (dt 0.01 s, c_z 0.26 m, N = 100) and its walk."""

from __future__ import annotations

import numpy as np
import pytest

from walker.lipm import ObserverWeights, observer_gain, preview_gains, simulate_observed_walk
from walker.lipm.paper_examples import LIPM, OBSERVER, PREVIEW, lateral_reference


@pytest.fixture(scope="session")
def lipm():
    return LIPM


@pytest.fixture(scope="session")
def gains():
    return preview_gains(LIPM, PREVIEW)


@pytest.fixture(scope="session")
def L():
    return observer_gain(LIPM, OBSERVER)


@pytest.fixture(scope="session")
def walk_ref():
    """Lateral reference ZMP [m] of the Fig. 2/3 walk, 451 frames."""
    return lateral_reference()


@pytest.fixture(scope="session")
def undisturbed(gains, L, walk_ref):
    z = np.zeros_like(walk_ref)
    return simulate_observed_walk(LIPM, gains, L, walk_ref, z, z)


__all__ = ["ObserverWeights"]

"""The strategy interface: estimates, the registry, the protocols."""

from __future__ import annotations

import numpy as np
import pytest

from walker.balance.base import (
    ADJUSTERS,
    LipmEstimate,
    NoAdjustment,
    PatternGenerator,
    StepAdjuster,
    make_adjuster,
)
from walker.balance.capture_point import CapturePointAdjuster
from walker.balance.lipm_testbed import straight_plan
from walker.balance.mpc import HerdtMpc
from walker.errors import ConfigError


def test_estimate_derived_quantities():
    est = LipmEstimate(0.3, [0.1, -0.02], [0.2, 0.4], [0.08, 0.0])
    omega = 6.0
    assert est.dcm(omega) == pytest.approx([0.1 + 0.2 / 6, -0.02 + 0.4 / 6])
    assert est.com_acc(omega) == pytest.approx([36 * 0.02, 36 * -0.02])


def test_estimate_rejects_bad_input_with_the_field_name():
    with pytest.raises(ConfigError, match=r"LipmEstimate\.com must have shape \(2,\), got \(3,\)"):
        LipmEstimate(0.0, [0, 0, 0], [0, 0], [0, 0])
    with pytest.raises(ConfigError, match=r"LipmEstimate\.com_vel must be finite everywhere; 1 of 2"):
        LipmEstimate(0.0, [0, 0], [np.nan, 0], [0, 0])


def test_registry_and_protocols():
    assert set(ADJUSTERS) == {"none", "capture_point"}
    assert isinstance(make_adjuster("none"), NoAdjustment)
    cp = make_adjuster("capture_point", com_height=0.27)
    assert isinstance(cp, CapturePointAdjuster) and cp.params.com_height == 0.27
    for a in (NoAdjustment(), cp):
        assert isinstance(a, StepAdjuster)
    assert isinstance(HerdtMpc(), PatternGenerator)
    plan = straight_plan(4)
    est = LipmEstimate(0.7, [0.0, 0.3], [0.0, 1.0], [0.0, 0.0])  # far off: only 'none' ignores it
    assert NoAdjustment().adjust(est, plan, plan) is None
    assert cp.adjust(est, plan, plan) is not None

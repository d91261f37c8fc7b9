"""Validated parameters of the cart-table model, the preview controller and the observer.

Units are SI throughout; every field states its unit. Validation raises :class:`walker.errors.ConfigError`
naming the field, the value and the valid range.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from walker.errors import ConfigError, check_finite, check_range


@dataclass(frozen=True)
class LipmParams:
    """The 3D-LIPM of paper eq. 1, discretised at ``dt``: p = c - (c_z / g) c''."""

    dt: float = 0.01  # [s] control period (paper: sampling frequency 1/dt)
    com_height: float = 0.26  # [m] constant CoM height c_z over the ground
    gravity: float = 9.81  # [m/s^2]

    def __post_init__(self) -> None:
        check_range("LipmParams.dt", self.dt, lo=0.0, lo_open=True, unit="s")
        check_range("LipmParams.com_height", self.com_height, lo=0.0, lo_open=True, unit="m")
        check_range("LipmParams.gravity", self.gravity, lo=0.0, lo_open=True, unit="m/s^2")

    @property
    def omega(self) -> float:
        """[1/s] natural frequency sqrt(g / c_z) of the pendulum."""
        return math.sqrt(self.gravity / self.com_height)


@dataclass(frozen=True)
class PreviewWeights:
    """Weights of the preview controller's cost J (paper eq. 5) and its preview length.

    ``Qe`` weighs the ZMP tracking error, ``Qx`` the ZMP increment through Q = diag(Qe, C^T Qx C) of eq. 7
    (the paper's choice: a scalar weight on the third state, the ZMP), ``R`` the increment of the input u =
    dp/dt.
    """

    horizon: int = 100  # [frames] N; the preview window holds N + 1 reference values
    Qe: float = 1.0  # [1/m^2] weight of (p - p_ref)^2
    Qx: float = 0.0  # [1/m^2] weight of (delta p)^2, >= 0
    R: float = 1e-6  # [s^2/m^2] weight of (delta u)^2, > 0

    def __post_init__(self) -> None:
        if isinstance(self.horizon, bool) or not isinstance(self.horizon, int | np.integer):
            raise ConfigError(f"PreviewWeights.horizon must be an integer number of frames, got {self.horizon!r}")
        check_range("PreviewWeights.horizon", self.horizon, lo=4, unit="frames")
        check_range("PreviewWeights.Qe", self.Qe, lo=0.0, lo_open=True)
        check_range("PreviewWeights.Qx", self.Qx, lo=0.0)
        check_range("PreviewWeights.R", self.R, lo=0.0, lo_open=True)


def _check_symmetric_definite(name: str, value: np.ndarray, shape: tuple[int, int], strict: bool) -> np.ndarray:
    m = np.asarray(value, dtype=float)
    if m.shape != shape:
        raise ConfigError(f"{name} must have shape {shape}, got {m.shape}")
    check_finite(name, m)
    if not np.allclose(m, m.T, rtol=1e-12, atol=1e-12 * max(1.0, float(np.abs(m).max()))):
        raise ConfigError(f"{name} must be symmetric")
    lo = float(np.linalg.eigvalsh(m).min())
    tol = 1e-12 * max(1.0, float(np.abs(m).max()))
    if strict and lo <= tol:
        raise ConfigError(f"{name} must be positive definite; smallest eigenvalue is {lo:.3g}, valid range is (0, inf)")
    if not strict and lo < -tol:
        raise ConfigError(
            f"{name} must be positive semidefinite; smallest eigenvalue is {lo:.3g}, valid range is [0, inf)"
        )
    m.setflags(write=False)
    return m


@dataclass(frozen=True)
class ObserverWeights:
    """Weights of the observer design (paper eq. 14): L = dlqr(A0^T, Cm^T, Ql, Ro)^T.

    ``Ql`` (3x3, positive semidefinite) weighs the state (c, dc/dt, p); ``Ro`` (2x2, positive definite) the
    two measurements (CoM position, ZMP). A larger Ro relative to Ql trusts the sensors less.
    """

    Ql: np.ndarray = field(default_factory=lambda: np.eye(3))
    Ro: np.ndarray = field(default_factory=lambda: np.eye(2))

    def __post_init__(self) -> None:
        Ql = _check_symmetric_definite("ObserverWeights.Ql", self.Ql, (3, 3), strict=False)
        Ro = _check_symmetric_definite("ObserverWeights.Ro", self.Ro, (2, 2), strict=True)
        object.__setattr__(self, "Ql", Ql)
        object.__setattr__(self, "Ro", Ro)

    def as_dict(self) -> dict[str, list[list[float]]]:
        return {"Ql": self.Ql.tolist(), "Ro": self.Ro.tolist()}

"""The One Euro filter (Casiez, Roussel and Vogel, CHI 2012) on 3D marker positions.

A first-order low-pass filter whose cutoff rises with speed: slow motion
(where jitter shows) is smoothed hard, fast motion (where lag shows) little.
Per sample, with ``dt`` the time step,

- ``alpha(fc) = 1 / (1 + tau / dt)``, ``tau = 1 / (2 pi fc)``;
- the speed ``dx = (x - x_prev_filtered) / dt`` is low-passed at
  ``d_cutoff`` Hz;
- ``fc = min_cutoff + beta |dx_filtered|`` and ``x_filtered = alpha(fc) x +
  (1 - alpha(fc)) x_prev_filtered``.

armcap filters the 3D marker positions, not the rotations: one filter per
marker on a 3-vector (the speed is the vector's length, so the filter is the
same in every direction), in body units (shoulder width 100) per second.
Filtering the markers keeps the arm a chain of rigid segments that the
solver then reads, the hinge plane included (rotations filtered one by one
would smooth a parent and its child apart), and a lost marker simply
restarts its own filter when it comes back (the pose hold covers the gap).

``beta`` is in 1 / (body units): at the default ``beta = 0.2`` a hand
moving at 100 units/s (about 40 cm/s) gets a cutoff 20 Hz above
``min_cutoff``. The default setting's added latency is measured by
``benchmarks/bench_solve.py`` (see docs/design.md). It is on by default:
on the simulator it takes the jitter out of a held arm (a straight arm read
2.6-2.8 degrees bent, 2.3-2.5 with it) and lowers the direction p95 of
fast motion, for a lag of a few milliseconds at speed.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from .errors import ArmcapError
from .types import FloatArray

#: The default setting of ``--smooth`` (Hz, 1 / body unit, Hz).
MIN_CUTOFF, BETA, D_CUTOFF = 1.0, 0.2, 1.0


class SmoothingError(ArmcapError):
    """Filter settings that cannot work (a cutoff not above 0, a negative beta)."""


def _alpha(cutoff: FloatArray | float, dt: float) -> FloatArray:
    tau = 1.0 / (2.0 * np.pi * np.asarray(cutoff, dtype=np.float64))
    return 1.0 / (1.0 + tau / dt)


class OneEuroFilter:
    """One Euro filters for m points of d coordinates, sample after sample.

    Args:
        min_cutoff: Hz, the cutoff at rest (lower = smoother when still, more lag).
        beta: speed coefficient, 1 / (units of the values) (higher = less lag when moving).
        d_cutoff: Hz, the cutoff of the speed estimate.

    Raises:
        SmoothingError: for a cutoff that is not a positive finite number or a negative beta.
    """

    def __init__(self, min_cutoff: float = MIN_CUTOFF, beta: float = BETA, d_cutoff: float = D_CUTOFF) -> None:
        for name, value in (("min_cutoff", min_cutoff), ("d_cutoff", d_cutoff)):
            if not (np.isfinite(value) and value > 0):
                raise SmoothingError(f"{name} must be a positive number of Hz, got {value!r}")
        if not (np.isfinite(beta) and beta >= 0):
            raise SmoothingError(f"beta must be a number >= 0, got {beta!r}")
        self.min_cutoff, self.beta, self.d_cutoff = float(min_cutoff), float(beta), float(d_cutoff)
        self.reset()

    def reset(self) -> None:
        """Forget the past: the next sample passes unfiltered."""
        self._x: FloatArray | None = None   # (m, d) last filtered value, nan = no state
        self._dx: FloatArray | None = None  # (m, d) last filtered speed
        self._t = -np.inf

    def filter(self, times: npt.ArrayLike, values: npt.ArrayLike) -> FloatArray:
        """Filter samples in time order (continuing from the last call).

        Args:
            times: (n,) float seconds, increasing (also across calls).
            values: (n, m, d) float; nan marks a missing point, whose filter
                restarts when it is seen again.

        Returns:
            (n, m, d) float, nan where the input is.

        Raises:
            ValueError: for bad shapes or times that do not increase.
        """
        t = np.asarray(times, dtype=np.float64)
        x = np.asarray(values, dtype=np.float64)
        if t.ndim != 1 or x.ndim != 3 or len(x) != len(t):
            raise ValueError(f"need times (n,) and values (n, m, d), got {t.shape} and {x.shape}")
        if len(t) and (not np.isfinite(t).all() or np.any(np.diff(t) <= 0) or t[0] <= self._t):
            raise ValueError("sample times must be finite and increase")
        if self._x is None or self._x.shape != x.shape[1:]:
            self._x = np.full(x.shape[1:], np.nan)
            self._dx = np.zeros(x.shape[1:])
        assert self._dx is not None
        out = np.empty_like(x)
        for i in range(len(t)):
            xi = x[i]
            seen = np.isfinite(xi).all(axis=-1, keepdims=True)
            fresh = seen & ~np.isfinite(self._x).all(axis=-1, keepdims=True)
            dt = t[i] - self._t
            dx = (xi - self._x) / dt
            dx_hat = _alpha(self.d_cutoff, dt) * dx + (1.0 - _alpha(self.d_cutoff, dt)) * self._dx
            cutoff = self.min_cutoff + self.beta * np.linalg.norm(dx_hat, axis=-1, keepdims=True)
            a = _alpha(cutoff, dt)
            x_hat = a * xi + (1.0 - a) * self._x
            x_hat = np.where(fresh, xi, x_hat)
            dx_hat = np.where(fresh, 0.0, dx_hat)
            self._x = np.where(seen, x_hat, np.nan)
            self._dx = np.where(seen, dx_hat, 0.0)
            self._t = t[i]
            out[i] = self._x
        return out

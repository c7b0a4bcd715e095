"""Keyframe tracks with minimum-jerk moves, and physiological tremor.

A track is a list of keyframes ``(time, values)``; between two keyframes the
values follow the minimum-jerk profile ``10 s^3 - 15 s^4 + 6 s^5`` (zero
velocity and acceleration at both ends), and a hold is two equal keyframes.
Tracks can be evaluated at any real time, so motion blur can sample between
frames.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..types import FloatArray


def minimum_jerk(s: FloatArray) -> FloatArray:
    """The minimum-jerk profile of progress ``s`` in [0, 1] (clipped), same shape."""
    s = np.clip(s, 0.0, 1.0)
    return s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)


@dataclass(frozen=True)
class Track:
    """Keyframes of a d-vector.

    Attributes:
        times : (k,) float, non-decreasing seconds.
        values : (k, d) float.
    """

    times: FloatArray
    values: FloatArray

    def at(self, t: FloatArray) -> FloatArray:
        """Values at times ``t`` : (n,) -> (n, d); constant outside the keyframes."""
        t = np.atleast_1d(np.asarray(t, float))
        k = len(self.times)
        if k == 1:
            return np.repeat(self.values[:1], len(t), axis=0)
        i = np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, k - 2)
        t0, t1 = self.times[i], self.times[i + 1]
        span = t1 - t0
        s = np.where(span > 0, (t - t0) / np.where(span > 0, span, 1.0), 1.0)
        w = minimum_jerk(s)[:, None]
        return self.values[i] * (1.0 - w) + self.values[i + 1] * w


class TrackBuilder:
    """Builds a :class:`Track` move by move.

    Args:
        value : (d,) float, the value at time ``start``.
        start: the time of the first keyframe, seconds.
    """

    def __init__(self, value: FloatArray, start: float = 0.0) -> None:
        self._times = [float(start)]
        self._values = [np.asarray(value, float).copy()]

    @property
    def now(self) -> float:
        """The time of the last keyframe."""
        return self._times[-1]

    @property
    def value(self) -> FloatArray:
        """The value of the last keyframe, (d,)."""
        return self._values[-1].copy()

    def move(self, value: FloatArray, seconds: float) -> "TrackBuilder":
        """Move to ``value`` over ``seconds`` (minimum jerk).

        Raises:
            ValueError: when ``seconds`` is negative or the shape differs.
        """
        value = np.asarray(value, float)
        if seconds < 0 or value.shape != self._values[0].shape:
            raise ValueError(f"bad move: {seconds} s to shape {value.shape}")
        self._times.append(self.now + float(seconds))
        self._values.append(value.copy())
        return self

    def hold(self, seconds: float) -> "TrackBuilder":
        """Stay at the current value for ``seconds``."""
        return self.move(self._values[-1], seconds)

    def build(self) -> Track:
        """The track so far."""
        return Track(np.array(self._times), np.array(self._values))


class Tremor:
    """Small smooth random angle noise: a drift (0.2-0.7 Hz) and a tremor (5-10 Hz).

    Args:
        rng: the random source.
        channels: the number of angle channels.
        amplitude: rough peak amplitude, degrees.
    """

    def __init__(self, rng: np.random.Generator, channels: int, amplitude: float = 0.4) -> None:
        self.freq = np.concatenate([rng.uniform(0.2, 0.7, (2, channels)), rng.uniform(5.0, 10.0, (2, channels))])
        self.phase = rng.uniform(0.0, 2.0 * np.pi, (4, channels))
        self.amp = amplitude * np.array([0.35, 0.25, 0.12, 0.08])[:, None] * rng.uniform(0.6, 1.0, (4, channels))

    def at(self, t: FloatArray) -> FloatArray:
        """Tremor at times ``t`` : (n,) -> (n, channels) degrees."""
        t = np.atleast_1d(np.asarray(t, float))
        arg = 2.0 * np.pi * self.freq[None] * t[:, None, None] + self.phase[None]
        return np.sum(self.amp[None] * np.sin(arg), axis=1)

"""When tracking is lost: hold the last pose, then ease to rest; ease back in when it returns.

Per bone, on frame times (seconds), with ``q`` the solved local rotation (nan
= not solvable this frame):

- while a bone is solved it shows ``q``;
- when it is lost it holds what it showed last for ``hold`` seconds, then
  turns to :data:`REST_POSE` over ``ease`` seconds;
- when it is solved again it turns from what it showed then to the live
  rotation over ``back`` seconds (the live rotation keeps moving meanwhile).

Every turn is a slerp whose weight follows the smoothstep ``3u^2 - 2u^3``
(zero speed at both ends), so nothing snaps: the shown rotation is
continuous in time whatever the tracking does. A bone never solved since
the start shows the rest pose; its first solve shows at once (at the start
the T-pose the tracking starts from, which the motion file must show).

The rest pose is a natural one, not the T-pose: upper arms hanging 80
degrees down from the T-pose (10 degrees out from the sides, so the hands
clear an avatar's hips), elbows bent 15 degrees forward about their hinge,
shoulders at rest.
"""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np
import numpy.typing as npt

from .errors import ArmcapError
from .types import FloatArray


class HoldError(ArmcapError):
    """Hold settings that cannot work (negative or non-finite durations, unknown bones)."""


def _axis_angle(axis: Sequence[float], degrees: float) -> FloatArray:
    half = np.radians(degrees) / 2.0
    return np.append(np.asarray(axis, dtype=np.float64) * np.sin(half), np.cos(half))


#: The rest pose a lost bone eases to (Unity convention, local rotations; see the module docstring).
REST_POSE: dict[str, FloatArray] = {
    "LeftUpperArm": _axis_angle([0.0, 0.0, 1.0], 80.0),
    "RightUpperArm": _axis_angle([0.0, 0.0, -1.0], 80.0),
    "LeftLowerArm": _axis_angle([0.0, 1.0, 0.0], 15.0),   # about the left elbow's hinge (+Y)
    "RightLowerArm": _axis_angle([0.0, -1.0, 0.0], 15.0),  # about the right elbow's hinge (-Y)
    "LeftShoulder": np.array([0.0, 0.0, 0.0, 1.0]),
    "RightShoulder": np.array([0.0, 0.0, 0.0, 1.0]),
}

#: Default seconds: hold the last pose, ease to rest, ease back in.
HOLD, EASE, BACK = 1.0, 1.0, 0.3


def smoothstep(u: npt.ArrayLike) -> FloatArray:
    """``3u^2 - 2u^3`` of ``u`` clipped to [0, 1] (same shape)."""
    u = np.clip(np.asarray(u, dtype=np.float64), 0.0, 1.0)
    return u * u * (3.0 - 2.0 * u)


def slerp(q0: npt.ArrayLike, q1: npt.ArrayLike, w: npt.ArrayLike) -> FloatArray:
    """Spherical interpolation of unit quaternions, the shorter way round.

    Args:
        q0: (..., 4) float ``(x, y, z, w)``, where ``w = 0``.
        q1: (..., 4) float, where ``w = 1``.
        w: (...) float weights (broadcast).

    Returns:
        (..., 4) float unit quaternions.
    """
    a = np.asarray(q0, dtype=np.float64)
    b = np.asarray(q1, dtype=np.float64)
    t = np.asarray(w, dtype=np.float64)[..., None]
    dot = np.sum(a * b, axis=-1, keepdims=True)
    b = np.where(dot < 0.0, -b, b)
    dot = np.abs(dot)
    theta = np.arccos(np.clip(dot, -1.0, 1.0))
    sin = np.sin(theta)
    with np.errstate(invalid="ignore", divide="ignore"):
        wa = np.where(sin > 1e-9, np.sin((1.0 - t) * theta) / sin, 1.0 - t)
        wb = np.where(sin > 1e-9, np.sin(t * theta) / sin, t)
    q = wa * a + wb * b
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def _duration(value: float, name: str) -> float:
    v = float(value)
    if not np.isfinite(v) or v < 0.0:
        raise HoldError(f"{name} must be a finite number of seconds >= 0, got {value!r}")
    return v


class PoseHold:
    """Hold, ease to rest and ease back in, bone by bone (see the module docstring).

    Args:
        bones: the bone names, in the order of the arrays' bone axis.
        hold: seconds a lost bone keeps its last shown rotation.
        ease: seconds it then takes to turn to rest (0 = at once, which snaps).
        back: seconds a bone that is solved again takes to turn to the live rotation.
        rest: bone name -> rest rotation ``(4,)``; :data:`REST_POSE` by default.

    Raises:
        HoldError: for a negative or non-finite duration, or a bone with no rest rotation.
    """

    def __init__(self, bones: Sequence[str], *, hold: float = HOLD, ease: float = EASE, back: float = BACK,
                 rest: Mapping[str, npt.ArrayLike] | None = None) -> None:
        self.bones = tuple(bones)
        self.hold = _duration(hold, "hold")
        self.ease = _duration(ease, "ease")
        self.back = _duration(back, "back")
        table = REST_POSE if rest is None else rest
        missing = [b for b in self.bones if b not in table]
        if missing:
            raise HoldError(f"no rest rotation for {', '.join(missing)}")
        self.rest = np.array([np.asarray(table[b], dtype=np.float64) for b in self.bones]).reshape(len(self.bones), 4)
        self.reset()

    def reset(self) -> None:
        """Start again: every bone at rest, never solved."""
        k = len(self.bones)
        self.shown = self.rest.copy()            # (k, 4) what each bone showed last
        self._good_at = np.full(k, np.nan)       # time each bone was last solved
        self._held = self.rest.copy()            # (k, 4) what a lost bone holds
        self._lost = np.ones(k, bool)            # lost (or never solved) as of the last frame
        self._back_at = np.full(k, np.nan)       # time a returning bone was solved again
        self._back_from = self.rest.copy()       # (k, 4) what it showed then
        self._time = -np.inf

    def apply(self, times: npt.ArrayLike, quats: npt.ArrayLike) -> FloatArray:
        """The rotations to show, frame after frame (continuing from the last call).

        Args:
            times: (n,) float seconds, increasing (also across calls; :meth:`reset` to start over).
            quats: (n, k, 4) float solved rotations in :attr:`bones` order, nan = not solved.

        Returns:
            (n, k, 4) float unit quaternions, never nan.

        Raises:
            ValueError: for bad shapes or times that do not increase.
        """
        t = np.asarray(times, dtype=np.float64)
        q = np.asarray(quats, dtype=np.float64)
        k = len(self.bones)
        if t.ndim != 1 or q.shape != (len(t), k, 4):
            raise ValueError(f"need times (n,) and quats (n, {k}, 4), got {t.shape} and {q.shape}")
        if len(t) and (not np.isfinite(t).all() or np.any(np.diff(t) <= 0) or t[0] <= self._time):
            raise ValueError("frame times must be finite and increase")
        out = np.empty_like(q)
        solved = np.isfinite(q).all(axis=(1, 2))  # (n,) every bone solved
        i, n = 0, len(t)
        while i < n:
            if solved[i] and not self._lost.any() and np.isnan(self._back_at).all():
                # The usual case, vectorised: every bone tracked and none easing in shows the live pose.
                j = i + int(np.argmin(solved[i:])) if not solved[i:].all() else n
                out[i:j] = q[i:j]
                self.shown = q[j - 1].copy()
                self._good_at[:] = t[j - 1]
                i = j
                continue
            out[i] = self._step(float(t[i]), q[i])
            i += 1
        if len(t):
            self._time = float(t[-1])
        return out

    def _step(self, t: float, q: FloatArray) -> FloatArray:
        good = np.isfinite(q).all(axis=1)
        shown = self.shown
        # Bones coming back: ease in from what they showed.
        returning = good & self._lost & np.isfinite(self._good_at)  # a first solve shows at once
        self._back_at[returning] = t if self.back > 0 else np.nan
        self._back_from[returning] = shown[returning]
        # Bones just lost: hold what they showed.
        leaving = ~good & ~self._lost
        self._held[leaving] = shown[leaving]
        live = np.where(good[:, None], q, self.rest)
        with np.errstate(invalid="ignore", divide="ignore"):
            u_back = (t - self._back_at) / self.back if self.back > 0 else np.ones(len(q))
        easing_in = good & (u_back < 1.0)
        self._back_at[good & ~easing_in] = np.nan
        new = np.where(easing_in[:, None], slerp(self._back_from, live, smoothstep(np.nan_to_num(u_back))), live)
        since = t - self._good_at
        with np.errstate(invalid="ignore", divide="ignore"):
            u_rest = np.where(since > self.hold, (since - self.hold) / self.ease if self.ease > 0 else 1.0, 0.0)
        lost_out = slerp(self._held, self.rest, smoothstep(np.nan_to_num(u_rest, nan=1.0)))
        new = np.where(good[:, None], new, lost_out)
        self._good_at[good] = t
        self._lost = ~good
        self.shown = new
        return new

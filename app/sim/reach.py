"""Arm states that put a hand where a scenario wants it (two-link inverse kinematics).

A scenario says where a hand goes (and roughly where the elbow points); this
module finds the arm state ``(az, el, twist, flex)`` (degrees, left-arm
convention of :mod:`armcap.sim.body`) that puts it there exactly for the
session's performer. Targets are world metres in the torso frame of a
*left* arm (the right arm's are mirrored x -> -x, as its states are).
"""

from __future__ import annotations

import numpy as np

from ..types import FloatArray
from .body import Performer, arm_directions


class ReachError(ValueError):
    """A hand target that the arm cannot reach."""


def _unit(v: FloatArray) -> FloatArray:
    n = float(np.linalg.norm(v))
    if n < 1e-12:
        raise ReachError("degenerate direction")
    return v / n


def _wrap_near(angle: float, near: float) -> float:
    """``angle`` plus a multiple of 360 so that it is within 180 of ``near`` (degrees)."""
    return angle + 360.0 * round((near - angle) / 360.0)


def arm_points(performer: Performer, state: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Elbow and hand, world metres, of left-arm states, torso unswayed.

    Args:
        performer: the proportions.
        state : (4,) or (n, 4) float degrees.

    Returns:
        elbow, hand : (3,) or (n, 3) float each.
    """
    state = np.asarray(state, float)
    u, f = arm_directions(np.atleast_2d(state))
    shoulder = np.array([performer.shoulder_width / 2.0, 0.0, 0.0])
    elbow = shoulder + performer.upper_arm * u
    hand = elbow + performer.forearm * f
    return (elbow[0], hand[0]) if state.ndim == 1 else (elbow, hand)


def reach(performer: Performer, hand: FloatArray, elbow_hint: FloatArray,
          near: FloatArray | None = None) -> FloatArray:
    """The left-arm state (4,) degrees whose hand is at ``hand``.

    Args:
        performer: the proportions (segment lengths).
        hand : (3,) float, world metres, left-arm torso frame.
        elbow_hint : (3,) float, the direction (from the shoulder) the elbow
            should lean toward; its part along shoulder->hand is ignored.
        near : (4,) float, a state whose az and twist the result is unwrapped
            toward (so that a move to it does not spin the arm round).

    Raises:
        ReachError: when the hand is farther than the arm's length or the
            hint is along the shoulder->hand line.
    """
    upper, fore = performer.upper_arm, performer.forearm
    shoulder = np.array([performer.shoulder_width / 2.0, 0.0, 0.0])
    to_hand = np.asarray(hand, float) - shoulder
    d = float(np.linalg.norm(to_hand))
    if d > upper + fore - 1e-6 or d < abs(upper - fore) + 1e-6:
        raise ReachError(f"hand target {np.round(hand, 3).tolist()} is {d:.3f} m from the shoulder; "
                         f"the arm reaches {abs(upper - fore):.3f}..{upper + fore:.3f} m")
    n = to_hand / d
    along = (upper * upper - fore * fore + d * d) / (2.0 * d)
    radius = np.sqrt(max(upper * upper - along * along, 0.0))
    hint = np.asarray(elbow_hint, float)
    e = _unit(hint - (hint @ n) * n)
    elbow = shoulder + along * n + radius * e
    u = _unit(elbow - shoulder)
    f = _unit(np.asarray(hand, float) - elbow)
    flex = float(np.degrees(np.arccos(np.clip(u @ f, -1.0, 1.0))))
    el = float(np.degrees(np.arcsin(np.clip(u[1], -1.0, 1.0))))
    az = float(np.degrees(np.arctan2(u[2], u[0])))
    # the bend direction at twist 0 (flex 90 makes the forearm that direction), then twist about u onto f
    _, bend0 = arm_directions(np.array([[az, el, 0.0, 90.0]]))
    perp = f - (f @ u) * u
    twist = 0.0
    if np.linalg.norm(perp) > 1e-9:
        perp = perp / np.linalg.norm(perp)
        twist = float(np.degrees(np.arctan2(np.cross(bend0[0], perp) @ u, bend0[0] @ perp)))
    if near is not None:
        az, twist = _wrap_near(az, float(near[0])), _wrap_near(twist, float(near[2]))
    return np.array([az, el, twist, flex])


def mirror(point: FloatArray) -> FloatArray:
    """A right-arm target in the left-arm frame (x -> -x), (3,)."""
    return np.asarray(point, float) * np.array([-1.0, 1.0, 1.0])

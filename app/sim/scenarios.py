"""The built-in scenarios: the free motion after the four calibration poses.

Each is a function of a :class:`~armcap.sim.script.Context` registered with
:func:`~armcap.sim.script.scenario`; it appends arm keyframes
``(az, el, twist, flex)`` (degrees, left-arm convention, mirrored for the
right arm) to ``ctx.arms`` until ``ctx.end``. Adding a scenario is adding a
function here.
"""

from __future__ import annotations

import numpy as np

from ..types import FloatArray
from .body import NOMINAL, arm_directions
from .script import Context, POSES_END, scenario
from .timeline import TrackBuilder

#: A relaxed arm: upper arm down and a little forward, forearm forward over the desk.
REST = np.array([70.0, -70.0, 10.0, 95.0])


def workspace_ok(states: FloatArray) -> bool:
    """Whether left-arm states ``(n, 4)`` keep a desk user's arm where ``slow`` allows.

    The hand stays on its own side of the midline, above the desk, in front
    of the body when it is in front of the torso, and clear of the head;
    the elbow flexes 0..130 degrees. Nominal proportions, world metres.
    """
    half, upper, fore = NOMINAL[0] / 2.0, NOMINAL[1], NOMINAL[2]
    u, f = arm_directions(states)
    elbow = np.array([half, 0.0, 0.0]) + upper * u
    hand = elbow + fore * f
    flex = states[:, 3]
    head = np.linalg.norm(hand - np.array([0.0, 0.2, 0.0]), axis=1)
    behind = (hand[:, 0] < 0.33) & (hand[:, 2] < 0.15)
    return bool(np.all(
        (flex >= 0.0) & (flex <= 130.0) & (hand[:, 0] >= 0.08) & (elbow[:, 0] >= 0.13)
        & (hand[:, 1] >= -0.33) & (elbow[:, 1] >= -0.34) & (hand[:, 1] <= 0.6)
        & ~behind & (hand[:, 2] >= -0.12) & (elbow[:, 2] >= -0.15) & (head >= 0.17)
    ))


def _path_ok(start: FloatArray, goal: FloatArray) -> bool:
    s = np.linspace(0.0, 1.0, 13)[:, None]
    return workspace_ok(start[None] * (1.0 - s) + goal[None] * s)


def _target(rng: np.random.Generator, kind: str, current: FloatArray) -> FloatArray:
    u = rng.uniform
    if kind == "reach":
        return np.array([u(55, 100), u(-20, 25), u(-40, 10), u(0, 35)])
    if kind == "raise":
        return np.array([u(0, 80), u(45, 80), u(-70, 0), u(0, 45)])
    if kind == "desk":
        return np.array([u(45, 95), u(-72, -45), u(-20, 30), u(60, 130)])
    if kind == "side":
        return np.array([u(-10, 35), u(-35, 25), u(-60, 0), u(0, 70)])
    # "bend": keep the upper arm, bend or straighten the elbow
    return np.array([current[0] + u(-10, 10), current[1] + u(-10, 10), current[2] + u(-15, 15), u(0, 130)])


def _slow_move(rng: np.random.Generator, arm: TrackBuilder, kind: str) -> None:
    """Append one move of ``kind`` (or a wave) to ``arm``, keeping to the workspace."""
    here = arm.value
    if kind == "wave":
        base = np.array([rng.uniform(0, 35), rng.uniform(10, 45), rng.uniform(-95, -70), 65.0])
        if not _path_ok(here, base):
            return
        arm.move(base, float(np.clip(np.abs(base - here).max() / 40.0, 1.4, 3.0)))
        for _ in range(int(rng.integers(2, 4))):
            for flex in (30.0, 100.0):
                arm.move(base + np.array([rng.uniform(-5, 5), 0.0, 0.0, flex - 65.0]), rng.uniform(0.6, 0.75))
        arm.move(base, 0.6).hold(rng.uniform(0.1, 0.5))
        return
    for _ in range(40):
        goal = _target(rng, kind, here)
        if _path_ok(here, goal):
            arm.move(goal, float(np.clip(np.abs(goal - here).max() / 40.0, 1.4, 3.5) + rng.uniform(0, 0.5)))
            arm.hold(rng.uniform(0.2, 0.8))
            return
    arm.hold(0.5)


@scenario("slow", 20.0, "slow, smooth, varied motion of both arms: waving, reaching, raising, elbow bending")
def slow(ctx: Context) -> None:
    """Each arm on its own: reach forward, raise, wave, rest at the desk, bend the elbow.

    Moves take 1.4-4 s (about 40 degrees/s), arms never cross and hands
    never pass behind the body (:func:`workspace_ok`).
    """
    kinds = ["reach", "raise", "wave", "desk", "side", "bend"]
    weights = np.array([0.22, 0.17, 0.13, 0.18, 0.15, 0.15])
    for side, arm in enumerate(ctx.arms):
        first = np.array([["reach", "raise"], ["side", "desk"]][side])
        kind = str(ctx.rng.choice(first))
        while arm.now < ctx.end:
            _slow_move(ctx.rng, arm, kind)
            kind = str(ctx.rng.choice(kinds, p=weights))


#: angle-check: (right held, left held, az, el, twist) of each orientation; both angles are held in each.
ANGLE_CHECK = [
    (True, True, 0.0, 0.0, -90.0),
    (True, False, 45.0, -20.0, 0.0),
    (False, True, 45.0, -20.0, 0.0),
    (True, True, 20.0, 40.0, -60.0),
    (True, True, 75.0, -30.0, -20.0),
    (True, False, 10.0, -25.0, -45.0),
    (False, True, 60.0, 15.0, -30.0),
]
ANGLE_MOVE, ANGLE_HOLD = 1.2, 2.0


@scenario("angle-check", POSES_END + len(ANGLE_CHECK) * 2 * (ANGLE_MOVE + ANGLE_HOLD) + 0.5,
          "the method paper's sec. 6.2 check: arms held still at elbow angles of exactly 180 and 90 degrees")
def angle_check(ctx: Context) -> None:
    """Hold each orientation of :data:`ANGLE_CHECK` straight (180) then bent (90), 2 s each.

    The held arms' flexion is exact (no tremor on flex); the other arm rests
    at :data:`REST`. Declares each hold in ``ctx.holds``.
    """
    right, left = ctx.arms
    for held_r, held_l, az, el, twist in ANGLE_CHECK:
        for angle in (180.0, 90.0):
            if right.now >= ctx.end:
                return
            pose = np.array([az, el, twist, 180.0 - angle])
            for arm, held in ((right, held_r), (left, held_l)):
                arm.move(pose if held else REST, ANGLE_MOVE).hold(ANGLE_HOLD)
            start = right.now - ANGLE_HOLD
            ctx.holds.append((start, right.now, angle, (held_r, held_l)))

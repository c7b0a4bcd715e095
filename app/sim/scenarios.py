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
from .body import NOMINAL, Primitive, arm_directions
from .reach import reach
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


# --- issue 3: scenarios that test tracking (crossing, hiding, clapping, punching, distractors, lighting) ---

#: A neutral pose between moves of the tracking scenarios: upper arm down and forward, forearm forward.
FRONT = np.array([80.0, -55.0, 0.0, 75.0])


def _sync(ctx: Context) -> float:
    """Hold every track (arms, torso, lighting) up to the latest one's time; that time."""
    now = max(ctx.arms[0].now, ctx.arms[1].now, ctx.torso.now, ctx.lighting.now)
    for track in (*ctx.arms, ctx.torso, ctx.lighting):
        if track.now < now:
            track.hold(now - track.now)
    return now


def _both(ctx: Context, right: FloatArray | None, left: FloatArray | None, seconds: float,
          yaw: float | None = None) -> None:
    """Move both arms (None: stay) and the torso's yaw (degrees, None: stay) over the same ``seconds``."""
    _sync(ctx)
    for arm, goal in zip(ctx.arms, (right, left)):
        arm.move(arm.value if goal is None else goal, seconds)
    torso = ctx.torso.value
    if yaw is not None:
        torso[1] = yaw
    ctx.torso.move(torso, seconds)


def _hold(ctx: Context, seconds: float) -> None:
    _both(ctx, None, None, seconds)


def _aim(ctx: Context, hand: FloatArray, hint: FloatArray, arm: int) -> FloatArray:
    """The state of arm ``arm`` (0 right, 1 left) putting its hand at ``hand`` (left-arm frame, metres).

    A target beyond 97% of the arm's length is pulled in along the shoulder->hand line.
    """
    p = ctx.performer
    shoulder = np.array([p.shoulder_width / 2.0, 0.0, 0.0])
    to_hand = np.asarray(hand, float) - shoulder
    most = 0.97 * (p.upper_arm + p.forearm)
    d = float(np.linalg.norm(to_hand))
    if d > most:
        hand = shoulder + to_hand * (most / d)
    return reach(p, hand, hint, ctx.arms[arm].value)


def _slow_arms(ctx: Context) -> None:
    """Both arms move as in ``slow`` (each on its own) until ``ctx.end``."""
    slow(ctx)


#: lighting: (gain, temperature) ranges of the drift; the lamp step's target and when it comes.
DIM, BRIGHT, LAMP_AFTER = (0.65, 0.72), (1.18, 1.25), 11.0


@scenario("lighting", 45.0, "slow motion under drifting exposure and white balance, and a lamp switched on")
def lighting(ctx: Context) -> None:
    """``slow`` motion while the whole image's exposure and colour temperature change.

    After the poses the light drifts over 6-8 s to dim and cold (gain
    0.65-0.72, i.e. -28..-35%, temperature -0.6..-0.9: blue up, red down),
    stays, then a lamp is switched on :data:`LAMP_AFTER` s into the motion
    (sooner in a short session: 40% and 55% of the motion time):
    one frame steps to bright and warm (gain 1.08-1.15, +0.6..+0.9), which
    then drifts on to :data:`BRIGHT` (+18..+25%) and from there wanders
    within the two (drifts of 5-9 s).
    """
    _slow_arms(ctx)
    u, light = ctx.rng.uniform, ctx.lighting
    free = ctx.end - POSES_END  # a short session (a test) gets the same events sooner
    light.move(np.array([u(*DIM), u(-0.9, -0.6)]), min(u(6.0, 8.0), 0.4 * free))
    light.hold(max(POSES_END + min(LAMP_AFTER, 0.55 * free) - light.now, 0.0))
    light.move(np.array([u(1.08, 1.15), u(0.6, 0.9)]), 0.0)  # the lamp: a step in one frame
    light.hold(u(0.5, 1.5)).move(np.array([u(*BRIGHT), u(0.8, 1.0)]), u(4.0, 6.0))
    while light.now < ctx.end:
        light.hold(u(0.5, 2.0)).move(np.array([u(DIM[0], BRIGHT[1]), u(-0.9, 1.0)]), u(5.0, 9.0))


#: distractor: a red mug on the desk (centre x, z; radius, height) and a pink cushion behind the
#: performer's left side (centre, semi-axes), world metres.
MUG = (-0.22, 0.30, 0.042, 0.10)
CUSHION = ((0.34, -0.21, -0.24), (0.17, 0.095, 0.05))


def distractor_props(ctx: Context, desk_top: float = -0.42) -> list[Primitive]:
    """The mug (the right glove's colour) and the cushion (the pink markers' colour)."""
    x, z, r, h = MUG
    mug = Primitive("cylinder", ctx.colours["right_hand"], np.array([x, desk_top, z]),
                    np.array([x, desk_top + h, z]), r)
    centre, semi = CUSHION
    cushion = Primitive("ellipsoid", ctx.colours["left_elbow"], np.array(centre), axes=np.diag(semi))
    return [mug, cushion]


@scenario("distractor", 45.0, "a red mug on the desk and a pink cushion behind the performer; the right hand "
                              "reaches to and around the mug")
def distractor(ctx: Context) -> None:
    """Marker-coloured objects in the room, visible all session, and motion that passes them.

    The mug (:data:`MUG`, the right glove's red) stands on the desk to the
    performer's right; the cushion (:data:`CUSHION`, the pink of the right
    shoulder and left elbow) sits behind the left shoulder, beside the
    torso, just below the shoulder bands in the T-pose. Between ``slow``
    moves the right hand reaches to the mug (its centre 6-14 cm from the
    mug's) and the left arm rests low, its pink elbow in front of the cushion.
    """
    ctx.props.extend(distractor_props(ctx))
    x, z, r, h = MUG
    right, left = ctx.arms
    kinds = ["reach", "raise", "wave", "desk", "side", "bend"]
    u = ctx.rng.uniform
    while right.now < ctx.end:
        for _ in range(int(ctx.rng.integers(1, 3))):  # reach to the mug, hover, touch, back
            goal = np.array([-x + u(-0.08, 0.08), -0.42 + h + u(0.03, 0.09), z + u(-0.02, 0.06)])
            right.move(_aim(ctx, goal, np.array([0.6, -1.0, -0.2]), 0), u(1.0, 1.8)).hold(u(0.3, 1.0))
            side = np.array([-x + u(0.07, 0.1) * ctx.rng.choice([-1.0, 1.0]), -0.42 + 0.06, z + u(-0.08, 0.03)])
            right.move(_aim(ctx, side, np.array([0.6, -1.0, -0.2]), 0), u(0.6, 1.0)).hold(u(0.2, 0.6))
        _slow_move(ctx.rng, right, str(ctx.rng.choice(kinds)))
    while left.now < ctx.end:
        low = np.array([u(25, 50), u(-80, -62), u(-10, 10), u(70, 110)])
        if u() < 0.45 and _path_ok(left.value, low):  # the elbow low, in front of the cushion
            left.move(low, u(1.2, 2.0)).hold(u(1.0, 2.5))
        else:
            _slow_move(ctx.rng, left, str(ctx.rng.choice(kinds)))


#: elbows: (az, el, twist, least flex, deepest flex) of each bend, left-arm convention; the
#: forearm points forward, up, down, back, inward, across the belly and behind the head; hands
#: stay above the desk.
ELBOW_BENDS = [
    (0.0, 0.0, 0.0, 5.0, 110.0),      # out to the side, forearm forward
    (0.0, 0.0, -90.0, 5.0, 110.0),    # forearm up
    (0.0, 0.0, 80.0, 5.0, 100.0),     # forearm down
    (0.0, -10.0, -130.0, 5.0, 100.0),  # forearm up and back
    (90.0, 0.0, 0.0, 5.0, 75.0),      # arm forward, forearm inward
    (90.0, 0.0, -90.0, 5.0, 110.0),   # arm forward, forearm up
    (80.0, -10.0, 80.0, 5.0, 80.0),   # arm forward, forearm down
    (90.0, -80.0, 0.0, 80.0, 125.0),   # hanging, forearm forward
    (80.0, -60.0, -70.0, 70.0, 120.0),  # hanging, forearm outward
    (60.0, -55.0, 60.0, 90.0, 120.0),   # hanging, forearm across the belly
    (80.0, 70.0, 0.0, 5.0, 110.0),    # raised, forearm over toward the face
    (60.0, 80.0, 180.0, 5.0, 110.0),  # raised, hand behind the head
    (45.0, -20.0, -45.0, 5.0, 120.0),  # diagonal, forearm up and forward
]
#: elbows: seconds of each part of a bend (move there, bend, hold, straighten).
ELBOW_TIMES = (1.0, 0.8, 0.2, 0.8)


@scenario("elbows", POSES_END + (len(ELBOW_BENDS) + 1) * sum(ELBOW_TIMES) + 0.5,
          "elbow flexion with the upper arm in many orientations: forearm up, down, forward, back, inward")
def elbows(ctx: Context) -> None:
    """Bend each elbow from nearly straight to deep and back at each of :data:`ELBOW_BENDS`.

    The arms take the bends in different orders (the right arm half the
    list ahead) so they never reach across at the same time. After the list,
    one arm twists about its own axis while straight and then bends: the
    hinge must come round through a straight arm.
    """
    move, bend, hold, back = ELBOW_TIMES
    for side, arm in enumerate(ctx.arms):
        order = ELBOW_BENDS[len(ELBOW_BENDS) // 2:] + ELBOW_BENDS[:len(ELBOW_BENDS) // 2] if side == 0 else ELBOW_BENDS
        for az, el, twist, least, deepest in order:
            jitter = ctx.rng.uniform(-8.0, 8.0, 3)
            pose = np.array([az + jitter[0], el + jitter[1], twist + jitter[2], least])
            here = arm.value.copy()
            if least > here[3]:  # bend first, then turn: the hand stays above the desk
                arm.move(np.append(here[:3], least), 0.3 * move)
            arm.move(pose, move)
            arm.move(pose + np.array([0.0, 0.0, 0.0, deepest - least]), bend).hold(hold)
            arm.move(pose, back)
        arm.move(np.array([30.0, 20.0, -60.0, 0.0]), move)
        arm.move(np.array([30.0, 20.0, 40.0, 0.0]), bend + hold)
        arm.move(np.array([30.0, 20.0, 40.0, 90.0]), back)

"""Scenarios that test tracking: crossing arms, hidden hands, clapping, punches, distractors, lighting.

Registered like :mod:`armcap.sim.scenarios` (which this builds on). Each
defaults to 45 s (the benchmark's length: 9 s of calibration poses, then 36 s
of the scenario) and works short (``seconds=12``) for tests: the events
come every few seconds. Hand targets are world metres in a left arm's torso
frame (the right arm's mirrored), reached exactly for the session's
performer by :func:`armcap.sim.reach.reach`. ``elbows`` (elbow flexion with
the upper arm in many orientations) lives here too.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from ..types import FloatArray
from .body import Performer, Primitive
from .reach import arm_points, reach
from .scenarios import _path_ok, _slow_move, slow
from .script import Context, POSES_END, scenario
from .timeline import minimum_jerk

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
MUG = (-0.34, 0.32, 0.042, 0.10)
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
    performer's right, 60+ px in the images from the right glove in every
    calibration pose; the cushion (:data:`CUSHION`, the pink of the right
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


def clear_of_body(performer: Performer, states: FloatArray, margin: float = 0.05) -> bool:
    """Whether left-arm states ``(n, 4)`` keep the elbow and hand outside the torso and head.

    Each point must be ``margin`` metres (about a marker's radius) outside
    the torso's and the head's ellipsoids of :func:`armcap.sim.body.torso_primitives`
    (unswayed torso frame).
    """
    w = performer.shoulder_width
    points = np.concatenate(arm_points(performer, np.atleast_2d(states)))
    for centre, semi in (((0.0, -0.27, -0.03), (0.44 * w, 0.31, 0.12)), ((0.0, 0.2, 0.0), (0.084, 0.11, 0.094))):
        q = (points - np.array(centre)) / (np.array(semi) + margin)
        if np.any(np.sum(q * q, axis=1) < 1.0):
            return False
    return True


def _draw(ctx: Context, sample: Callable[[], FloatArray], start: FloatArray, tries: int = 60) -> FloatArray:
    """A state from ``sample`` whose path from ``start`` stays clear of the body (the last try otherwise)."""
    goal = sample()
    for _ in range(tries):
        s = np.linspace(0.0, 1.0, 9)[:, None]
        if clear_of_body(ctx.performer, start[None] * (1.0 - s) + goal[None] * s):
            return goal
        goal = sample()
    return goal


@scenario("crossing", 45.0, "arms crossing in front of the chest: each elbow in front of the other shoulder "
                            "(same-colour markers pass each other), folded arms, hugging")
def crossing(ctx: Context) -> None:
    """Same-colour markers pass each other in the images, again and again.

    Each round is one of (chosen at random, every kind once per four):

    - ``left``: the left upper arm across the chest (az 140-152) at shoulder
      height while the torso turns right 32-40 degrees: the pink left elbow
      passes in front of the pink right shoulder (seen from the left camera);
    - ``right``: the same mirrored, the yellow-green right elbow in front of
      the yellow-green left shoulder;
    - ``fold``: both arms folded in front of the chest, forearms crossing;
    - ``hug``: both hands to the opposite shoulders, elbows at the midline,
      the torso turning 10-25 degrees either way.

    Moves take 0.9-1.4 s and holds 0.3-0.8 s, with a return to :data:`FRONT`
    between rounds. Elbows and hands stay outside the torso and head
    (:func:`clear_of_body`). The arm's own reach cannot take an elbow past
    the other shoulder (the shoulders are farther apart than the upper arm
    is long); the torso's turn is what brings them over each other.
    """
    u = ctx.rng.uniform
    kinds = ["left", "right", "fold", "hug"]
    while _sync(ctx) < ctx.end:
        for kind in ctx.rng.permutation(kinds):
            right, left = (arm.value for arm in ctx.arms)
            if kind in ("left", "right"):
                across = _draw(ctx, lambda: np.array([u(140, 152), u(-5, 15), u(-40, 0), u(30, 70)]),
                               (left, right)[kind == "right"])
                aside = np.array([u(10, 30), u(-65, -45), u(-20, 10), u(30, 60)])
                yaw = u(32, 40) * (-1.0 if kind == "left" else 1.0)
                goals = (aside, across) if kind == "left" else (across, aside)
            elif kind == "fold":
                goals = tuple(_draw(ctx, lambda: np.array([u(120, 135), u(-35, -20), u(-20, 20), u(95, 120)]), s)
                              for s in (right, left))
                yaw = u(-12, 12)
            else:
                goals = tuple(_draw(ctx, lambda: np.array([u(125, 140), u(0, 15), u(-100, -70), u(110, 130)]), s)
                              for s in (right, left))
                yaw = u(10, 25) * ctx.rng.choice([-1.0, 1.0])
            _both(ctx, goals[0], goals[1], u(0.9, 1.4), yaw)
            _hold(ctx, u(0.3, 0.8))
            _both(ctx, FRONT + np.array([u(-8, 8), u(-8, 8), 0, u(-10, 10)]),
                  FRONT + np.array([u(-8, 8), u(-8, 8), 0, u(-10, 10)]), u(0.9, 1.4), u(-4, 4))
            _hold(ctx, u(0.1, 0.4))
            if ctx.arms[0].now >= ctx.end:
                return


#: hide: hand targets (left-arm frame, metres; low and high corner of a box) behind the head and
#: behind the back, the waypoints on the way there, and the elbow hints.
BEHIND_HEAD = ((-0.03, 0.19, -0.2), (0.03, 0.24, -0.17))
BEHIND_BACK = ((-0.02, -0.25, -0.27), (0.06, -0.18, -0.23))
WAYPOINT = {"head": ((0.22, 0.28, -0.05), (1.0, 0.4, -0.2)), "back": ((0.34, -0.28, -0.06), (1.0, -0.2, -0.5))}
HINT = {"head": (0.6, 1.0, -0.2), "back": (0.8, -0.6, -0.6)}


def _hide_moves(ctx: Context, where: str) -> tuple[FloatArray, FloatArray]:
    """Waypoint and hidden states of one arm (left-arm convention) for ``where`` in ("head", "back")."""
    lo, hi = BEHIND_HEAD if where == "head" else BEHIND_BACK
    point, hint = WAYPOINT[where]
    way = reach(ctx.performer, np.array(point), np.array(hint))
    hidden = reach(ctx.performer, ctx.rng.uniform(lo, hi), np.array(HINT[where]), way)
    return way, hidden


@scenario("hide", 45.0, "a hand hidden behind the head or behind the back for 1-2.5 s, then back in view")
def hide(ctx: Context) -> None:
    """Hands disappear behind the performer and come back.

    Each round, one hand (sometimes both, one behind the head and one behind
    the back) goes through a waypoint beside the head or the hip to a
    hidden spot (:data:`BEHIND_HEAD`, :data:`BEHIND_BACK`), stays 1-2.5 s,
    and comes back the same way to the front (:data:`FRONT`) or the desk.
    The renderer's occlusion makes the glove unseen; the truth's
    visibility says so.
    """
    u = ctx.rng.uniform
    while _sync(ctx) < ctx.end:
        plan: list[str | None] = [None, None]
        if u() < 0.3:
            plan = list(ctx.rng.permutation(["head", "back"]))
        else:
            plan[int(ctx.rng.integers(2))] = str(ctx.rng.choice(["head", "back"]))
        moves = [None if where is None else _hide_moves(ctx, where) for where in plan]
        t = u(0.8, 1.2)
        _both(ctx, *(None if m is None else m[0] for m in moves), t)
        _both(ctx, *(None if m is None else m[1] for m in moves), u(0.6, 1.0))
        _hold(ctx, u(1.0, 2.5))
        _both(ctx, *(None if m is None else m[0] for m in moves), u(0.6, 1.0))
        rest = [None if m is None else FRONT + np.array([u(-10, 10), u(-10, 10), 0, u(-15, 15)]) for m in moves]
        _both(ctx, rest[0], rest[1], t)
        _hold(ctx, u(0.3, 1.0))


#: clap: the hand centre's distance from the midline when the gloves touch and when open, metres.
CLAP_SHUT, CLAP_OPEN = (0.040, 0.046), (0.15, 0.22)


@scenario("clap", 45.0, "clapping in front of the chest: the red and blue gloves meet, 3-6 claps a round")
def clap(ctx: Context) -> None:
    """Rounds of 3-6 claps in front of the chest, between ``slow``-like rests.

    The gloves (radius 4.5 cm) meet with their centres 8-9 cm apart
    (:data:`CLAP_SHUT`) at 28-36 cm in front of the shoulders, chest to chin
    height; each clap closes in 0.18-0.25 s, touches for 2-3 frames and
    opens in 0.2-0.25 s. Between rounds the hands rest (:data:`FRONT`).
    """
    u = ctx.rng.uniform
    hint = np.array([1.0, -1.0, 0.0])
    while _sync(ctx) < ctx.end:
        y, z = u(-0.12, 0.05), u(0.28, 0.36)
        opened = [np.array([u(*CLAP_OPEN), y + u(-0.02, 0.02), z + u(-0.02, 0.02)]) for _ in range(2)]
        _both(ctx, _aim(ctx, opened[0], hint, 0), _aim(ctx, opened[1], hint, 1), u(0.8, 1.2))
        for _ in range(int(ctx.rng.integers(3, 7))):
            shut = [np.array([u(*CLAP_SHUT), y, z]) for _ in range(2)]
            _both(ctx, _aim(ctx, shut[0], hint, 0), _aim(ctx, shut[1], hint, 1), u(0.18, 0.25))
            _hold(ctx, u(0.05, 0.09))
            _both(ctx, _aim(ctx, opened[0], hint, 0), _aim(ctx, opened[1], hint, 1), u(0.2, 0.25))
        _both(ctx, FRONT + np.array([u(-10, 10), u(-10, 10), 0, u(-15, 15)]),
              FRONT + np.array([u(-10, 10), u(-10, 10), 0, u(-15, 15)]), u(0.8, 1.3))
        _hold(ctx, u(0.5, 1.5))


#: punch: peak hand speed of a punch, m/s.
PUNCH_SPEED = (3.0, 4.0)


def _time_for(performer: Performer, start: FloatArray, goal: FloatArray, speed: float) -> float:
    """The duration (s) of a minimum-jerk move between two arm states whose hand peaks at ``speed`` m/s."""
    t = np.linspace(0.0, 1.0, 201)
    states = start[None] + (goal - start)[None] * minimum_jerk(t)[:, None]
    hands = arm_points(performer, states)[1]
    peak = float(np.max(np.linalg.norm(np.diff(hands, axis=0), axis=1)) / (t[1] - t[0]))  # m/s for a 1 s move
    return peak / speed


def _punch_round(ctx: Context, side: int) -> None:
    """One arm (0 right, 1 left) throws a jab, a hook or an uppercut from the guard and returns."""
    u = ctx.rng.uniform
    down = np.array([0.5, -1.0, 0.0])
    guard = _aim(ctx, np.array([u(0.08, 0.14), u(0.02, 0.12), u(0.16, 0.22)]), down, side)
    kind = str(ctx.rng.choice(["jab", "hook", "uppercut"], p=[0.45, 0.35, 0.2]))
    goals: list[FloatArray] = []
    if kind == "jab":
        goals.append(np.array([u(0.0, 0.15), u(-0.02, 0.12), u(0.5, 0.53)]))
        times = [u(0.13, 0.17)]
    elif kind == "hook":
        goals += [np.array([u(0.42, 0.48), u(0.0, 0.06), u(0.18, 0.24)]), np.array([u(-0.06, 0.02), u(0.0, 0.06), u(0.38, 0.44)])]
        times = [u(0.25, 0.35), u(0.16, 0.2)]
    else:
        goals += [np.array([u(0.12, 0.18), u(-0.28, -0.22), u(0.22, 0.28)]), np.array([u(0.04, 0.1), u(0.12, 0.18), u(0.38, 0.44)])]
        times = [u(0.25, 0.35), u(0.13, 0.17)]
    arm = ctx.arms[side]
    for goal, t in zip(goals, times):
        state = _aim(ctx, goal, down, side)
        arm.move(state, max(t, _time_for(ctx.performer, arm.value, state, u(*PUNCH_SPEED))))
    arm.move(guard, max(u(0.22, 0.3), _time_for(ctx.performer, arm.value, guard, 2.5)))


@scenario("punch", 45.0, "fast punches and swings (hand speeds up to 3-4 m/s) from a boxing guard, motion-blurred")
def punch(ctx: Context) -> None:
    """Combinations of jabs, hooks and uppercuts from a guard, between rests.

    A round raises both hands to the guard (fists by the chin), then
    throws 3-7 punches, alternating arms mostly: a jab straight forward
    (about 0.15 s out), a hook from wide to
    across the front, or an uppercut from low to chin height; back to the
    guard in 0.22-0.3 s. Each punch's duration is set so that the hand
    peaks at :data:`PUNCH_SPEED` (3-4 m/s). The renderer blurs each frame over half a frame's
    time, with more sub-frames the faster a marker's image moves (see
    :class:`armcap.sim.session.Session`). Rounds end at :data:`FRONT`.
    """
    u = ctx.rng.uniform
    down = np.array([0.5, -1.0, 0.0])
    while _sync(ctx) < ctx.end:
        guards = [_aim(ctx, np.array([u(0.08, 0.14), u(0.02, 0.12), u(0.16, 0.22)]), down, side) for side in (0, 1)]
        _both(ctx, guards[0], guards[1], u(0.8, 1.2))
        side = int(ctx.rng.integers(2))
        for _ in range(int(ctx.rng.integers(3, 8))):
            _punch_round(ctx, side)
            _hold(ctx, u(0.05, 0.3))
            side = 1 - side if u() < 0.75 else side
        _hold(ctx, u(0.2, 0.5))
        _both(ctx, FRONT + np.array([u(-10, 10), u(-10, 10), 0, u(-15, 15)]),
              FRONT + np.array([u(-10, 10), u(-10, 10), 0, u(-15, 15)]), u(0.8, 1.3))
        _hold(ctx, u(0.5, 1.5))

"""The script of a session: the four calibration poses, then a scenario.

Every session starts with the interface page's four calibration poses, each
held for :data:`HOLD` seconds a few degrees off the ideal (seeded) with a
little tremor, joined by :data:`MOVE`-second minimum-jerk moves; pose 1 (the
T-pose) is held from frame 0. Then the scenario's free motion runs to the
end. Arm states are ``(az, el, twist, flex)`` degrees (see
:mod:`armcap.sim.body`); the right arm's are mirrored from the left's.

A scenario is a function registered with :func:`scenario`; it gets a
:class:`Context` (two :class:`~armcap.sim.timeline.TrackBuilder`, right and
left, positioned at the end of pose 4) and appends keyframes until
``ctx.end``. See :mod:`armcap.sim.scenarios` for the built-in ones.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..errors import ArmcapError
from ..markers import MARKERS, REFERENCE_COLOURS, parse_colour
from ..types import FloatArray
from .body import Performer, Primitive
from .timeline import Track, TrackBuilder, Tremor


class SimError(ArmcapError):
    """A simulator request that cannot be met (unknown scenario, too short, bad option)."""


#: Seconds each calibration pose is held, and of each move between poses.
HOLD, MOVE = 1.5, 1.0
#: The ideal arm state (az, el, twist, flex) of each calibration pose.
POSES = np.array([
    [0.0, 0.0, 0.0, 0.0],     # 1 T-pose
    [90.0, 0.0, 0.0, 0.0],    # 2 forward
    [90.0, 90.0, 0.0, 0.0],   # 3 up
    [90.0, -90.0, 0.0, 90.0],  # 4 elbows in
])
#: Seconds from the start to the end of pose 4's hold.
POSES_END = 4 * HOLD + 3 * MOVE
#: Gain per unit of colour temperature shift on (blue, green, red): +1 is a warm lamp, -1 cold daylight.
WARM = np.array([-0.15, 0.0, 0.15])


@dataclass
class Context:
    """What a scenario function works with.

    Attributes:
        rng: the scenario's random source.
        arms: right and left arm track builders.
        end: the session length, seconds; add keyframes until at least this.
        holds: (start, end, elbow angle, (right, left)) of each still hold
            the scenario declares, seconds and degrees.
        performer: the session's proportions (for :func:`armcap.sim.reach.reach`).
        colours: marker name -> (r, g, b) as the cameras see them.
        torso: a track of (pitch, yaw, roll) degrees and (x, y, z) metres
            added to the random sway, at zero until the end of pose 4.
        lighting: a track of (exposure gain, colour temperature shift) applied
            to the whole image (see :data:`WARM`), (1, 0) until the end of pose 4.
        props: static solids in the room (world metres), e.g. a marker-coloured mug.
    """

    rng: np.random.Generator
    arms: tuple[TrackBuilder, TrackBuilder]
    end: float
    holds: list[tuple[float, float, float, tuple[bool, bool]]] = field(default_factory=list)
    performer: Performer = field(default_factory=Performer)
    colours: dict[str, tuple[int, int, int]] = field(
        default_factory=lambda: {m: parse_colour(REFERENCE_COLOURS[m], m) for m in MARKERS})
    torso: TrackBuilder = field(default_factory=lambda: TrackBuilder(np.zeros(6)).hold(POSES_END))
    lighting: TrackBuilder = field(default_factory=lambda: TrackBuilder(np.array([1.0, 0.0])).hold(POSES_END))
    props: list[Primitive] = field(default_factory=list)


ScenarioFn = Callable[[Context], None]


@dataclass(frozen=True)
class Scenario:
    """A registered scenario: its function, default length and a one-line description."""

    name: str
    fn: ScenarioFn
    seconds: float
    description: str


#: name -> Scenario, filled by :func:`scenario`.
SCENARIOS: dict[str, Scenario] = {}


def scenario(name: str, seconds: float, description: str) -> Callable[[ScenarioFn], ScenarioFn]:
    """Register a scenario function under ``name`` with its default length in seconds."""

    def register(fn: ScenarioFn) -> ScenarioFn:
        SCENARIOS[name] = Scenario(name, fn, float(seconds), description)
        return fn

    return register


@dataclass(frozen=True)
class Script:
    """The arms' and torso's motion over a session.

    Attributes:
        duration: seconds.
        arms: right and left arm tracks of (az, el, twist, flex).
        sway: torso track of (pitch, yaw, roll) degrees and (x, y, z) metres.
        tremor: angle noise of (az, el, twist) of both arms (6 channels).
        pose_holds : (4, 2) float, start and end second of each pose's hold.
        holds: the scenario's declared still holds (see :class:`Context`).
        torso: the scenario's torso motion, added to ``sway``.
        lighting: (exposure gain, colour temperature shift) over time.
        props: static solids in the room, world metres.
    """

    duration: float
    arms: tuple[Track, Track]
    sway: Track
    tremor: Tremor
    pose_holds: FloatArray
    holds: list[tuple[float, float, float, tuple[bool, bool]]]
    torso: Track | None = None
    lighting: Track | None = None
    props: list[Primitive] = field(default_factory=list)

    def arm_states(self, t: FloatArray) -> FloatArray:
        """Arm states at times ``t`` : (n,) -> (n, 2, 4) degrees, tremor included (not on flex)."""
        t = np.atleast_1d(np.asarray(t, float))
        out = np.stack([self.arms[0].at(t), self.arms[1].at(t)], axis=1)
        out[:, :, :3] += self.tremor.at(t).reshape(-1, 2, 3)
        return out

    def sway_at(self, t: FloatArray) -> FloatArray:
        """Torso sway at times ``t`` : (n,) -> (n, 6), the scenario's torso motion included."""
        out = self.sway.at(t)
        return out if self.torso is None else out + self.torso.at(t)

    def gains(self, t: FloatArray) -> FloatArray | None:
        """Image gains on (blue, green, red) at times ``t`` : (n,) -> (n, 3), or None without a lighting change."""
        if self.lighting is None:
            return None
        light = self.lighting.at(t)
        return light[:, :1] * (1.0 + light[:, 1:2] * WARM[None])


def _pose_states(rng: np.random.Generator, jitter: float) -> FloatArray:
    """The four poses as held: (4, 2, 4), each a few degrees off the ideal."""
    states = np.repeat(POSES[:, None], 2, axis=1).copy()
    states[:, :, :2] += rng.uniform(-jitter, jitter, (4, 2, 2))
    straight = np.array([True, True, True, False])
    states[straight, :, 3] = rng.uniform(0.0, jitter, (3, 2))
    states[3, :, 3] += rng.uniform(-jitter, jitter, 2)
    return states


def _sway_track(rng: np.random.Generator, start: float, end: float, scale: float) -> Track:
    builder = TrackBuilder(np.zeros(6), 0.0).hold(start)
    limits = scale * np.array([1.5, 2.0, 1.0, 0.004, 0.003, 0.004])
    while builder.now < end:
        builder.move(rng.uniform(-limits, limits), rng.uniform(2.0, 4.0))
    return builder.build()


def build_script(name: str, seconds: float | None, rng: np.random.Generator, pose_jitter: float = 3.0,
                 sway: float = 1.0, fps: float = 30.0, performer: Performer | None = None,
                 colours: dict[str, tuple[int, int, int]] | None = None) -> Script:
    """The script of scenario ``name``.

    Args:
        name: a key of :data:`SCENARIOS`.
        seconds: total length, or None for the scenario's default.
        rng: the random source.
        pose_jitter: how far (degrees, at most 5) each held pose is off the ideal.
        sway: torso sway scale (1 = a few mm and degrees; 0 = none).
        fps: the frame rate, to check the length.
        performer: the proportions scenarios aim the hands with (nominal by default).
        colours: marker name -> (r, g, b), for marker-coloured props (the reference colours by default).

    Raises:
        SimError: for an unknown scenario, a length too short for the
            calibration poses plus one second of motion, or a bad option.
    """
    from . import scenarios, stress  # noqa: F401  (registers the built-in scenarios)

    if name not in SCENARIOS:
        raise SimError(f"unknown scenario {name!r}; known: {', '.join(sorted(SCENARIOS))}")
    if not 0.0 <= pose_jitter <= 5.0:
        raise SimError(f"pose_jitter must be within 0..5 degrees, got {pose_jitter}")
    if not 0.0 <= sway <= 3.0:
        raise SimError(f"sway must be within 0..3, got {sway}")
    spec = SCENARIOS[name]
    duration = spec.seconds if seconds is None else float(seconds)
    least = POSES_END + 1.0
    if not np.isfinite(duration) or duration * fps < round(least * fps):
        raise SimError(f"seconds={duration:g} is too short: the four calibration poses take "
                       f"{POSES_END:g} s, so give at least {least:g} s")
    states = _pose_states(rng, pose_jitter)
    right, left = TrackBuilder(states[0, 0]), TrackBuilder(states[0, 1])
    holds = []
    for k in range(4):
        if k:
            right.move(states[k, 0], MOVE)
            left.move(states[k, 1], MOVE)
        holds.append((right.now, right.now + HOLD))
        right.hold(HOLD)
        left.hold(HOLD)
    ctx = Context(rng, (right, left), duration)
    if performer is not None:
        ctx.performer = performer
    if colours is not None:
        ctx.colours = dict(colours)
    spec.fn(ctx)
    for arm in ctx.arms:
        if arm.now < duration:
            arm.hold(duration - arm.now)
    torso, lighting = ctx.torso.build(), ctx.lighting.build()
    return Script(
        duration=duration,
        arms=(right.build(), left.build()),
        sway=_sway_track(rng, POSES_END, duration, sway),
        tremor=Tremor(rng, 6),
        pose_holds=np.array(holds),
        holds=ctx.holds,
        torso=torso if np.any(torso.values) else None,
        lighting=lighting if np.any(lighting.values != lighting.values[0]) else None,
        props=list(ctx.props),
    )

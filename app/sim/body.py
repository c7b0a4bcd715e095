"""The simulated performer: proportions, arm kinematics and body primitives.

Everything here is in the *world* frame: metres, with the body frame's axes
(+X the performer's left, +Y up, +Z forward toward the cameras) and origin
midway between the two shoulder markers as seated at calibration. The body
frame of the interface page is this frame scaled by ``100 / shoulder_width``.

An arm's state is four angles in degrees, ``(az, el, twist, flex)``, given
for the *left* arm and mirrored (x -> -x) for the right one:

- ``az``: horizontal angle of the upper arm from straight out to the side
  (0) toward the front (90);
- ``el``: elevation of the upper arm (90 up, -90 hanging down);
- ``twist``: rotation of the upper arm about its own axis; 0 bends the
  elbow forward in a T-pose, negative turns the forearm up;
- ``flex``: elbow flexion, 0 straight; the elbow angle is ``180 - flex``.

The elbow bends only in the plane the twist sets and only one way
(``flex >= 0``), so it never hyperextends.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..types import FloatArray

#: Nominal lengths in metres: shoulder marker to shoulder marker, upper arm, forearm.
NOMINAL = (0.38, 0.285, 0.285)

SHIRT = (58, 60, 64)       # charcoal (RGB)
SLEEVE = (66, 67, 72)
SKIN = (214, 176, 152)
HAIR = (52, 40, 33)

#: The glove: a capsule of this half-length along the forearm and radius round the hand centre; the
#: forearm ends at the wrist, this far from the hand centre, inside the glove's cuff. Metres.
GLOVE = (0.015, 0.045)
WRIST = 0.04

#: Pivot of the torso's sway (the seat), metres.
SWAY_PIVOT = np.array([0.0, -0.45, 0.0])


@dataclass(frozen=True)
class Performer:
    """Proportions of one seated performer, metres.

    Attributes:
        shoulder_width: distance between the two shoulder markers.
        upper_arm: shoulder marker to elbow marker.
        forearm: elbow marker to the hand (glove) centre.
    """

    shoulder_width: float = NOMINAL[0]
    upper_arm: float = NOMINAL[1]
    forearm: float = NOMINAL[2]

    @classmethod
    def random(cls, rng: np.random.Generator, variation: float = 0.04) -> "Performer":
        """A performer whose segments differ from nominal by up to ``variation`` each.

        Raises:
            ValueError: when ``variation`` is outside [0, 0.2].
        """
        if not 0.0 <= variation <= 0.2:
            raise ValueError(f"proportion variation must be in [0, 0.2], got {variation}")
        f = 1.0 + rng.uniform(-variation, variation, 3)
        return cls(NOMINAL[0] * f[0], NOMINAL[1] * f[1], NOMINAL[2] * f[2])

    @property
    def unit(self) -> float:
        """Metres per body-frame unit (shoulder width / 100)."""
        return self.shoulder_width / 100.0


def rotation(angles_deg: FloatArray) -> FloatArray:
    """Rotation matrices from (pitch about X, yaw about Y, roll about Z) degrees.

    Args:
        angles_deg : (n, 3) float.

    Returns:
        (n, 3, 3) float, R = Rz @ Ry @ Rx.
    """
    a = np.radians(np.asarray(angles_deg, float))
    cx, cy, cz = np.cos(a).T
    sx, sy, sz = np.sin(a).T
    one, zero = np.ones_like(cx), np.zeros_like(cx)
    rx = np.stack([one, zero, zero, zero, cx, -sx, zero, sx, cx], -1).reshape(-1, 3, 3)
    ry = np.stack([cy, zero, sy, zero, one, zero, -sy, zero, cy], -1).reshape(-1, 3, 3)
    rz = np.stack([cz, -sz, zero, sz, cz, zero, zero, zero, one], -1).reshape(-1, 3, 3)
    return rz @ ry @ rx


def arm_directions(state: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Unit upper-arm and forearm directions of left-arm states.

    Args:
        state : (n, 4) float, (az, el, twist, flex) degrees.

    Returns:
        upper, fore : (n, 3) float each, in the torso frame of a left arm.
    """
    az, el, tw, fx = np.radians(np.asarray(state, float)).T
    u = np.stack([np.cos(el) * np.cos(az), np.sin(el), np.cos(el) * np.sin(az)], -1)
    # Swing +X onto u (shortest rotation) and carry the T-pose bend direction +Z with it.
    k = np.stack([np.zeros_like(az), -u[:, 2], u[:, 1]], -1)
    s = np.linalg.norm(k, axis=1)
    k = np.where(s[:, None] > 1e-12, k / np.maximum(s, 1e-12)[:, None], 0.0)
    c = u[:, 0]
    ez = np.array([0.0, 0.0, 1.0])
    f = ez * c[:, None] + np.cross(k, ez) * s[:, None] + k * (k[:, 2] * (1.0 - c))[:, None]
    # Twist the bend direction about u (Rodrigues; f is perpendicular to u).
    f = f * np.cos(tw)[:, None] + np.cross(u, f) * np.sin(tw)[:, None]
    fore = u * np.cos(fx)[:, None] + f * np.sin(fx)[:, None]
    return u, fore


def skeleton(performer: Performer, arms: FloatArray, sway: FloatArray) -> FloatArray:
    """World positions of the six markers and the torso transform.

    Args:
        performer: the proportions.
        arms : (n, 2, 4) float, right then left arm state (degrees).
        sway : (n, 6) float, torso (pitch, yaw, roll) degrees and offset metres.

    Returns:
        (n, 9, 3) float: the six markers in :data:`armcap.markers.MARKERS`
        order, then the torso rotation's three columns (its X, Y, Z axes).
    """
    arms = np.asarray(arms, float)
    sway = np.asarray(sway, float)
    n = arms.shape[0]
    rot = rotation(sway[:, :3])
    origin = SWAY_PIVOT + np.einsum("nij,j->ni", rot, -SWAY_PIVOT) + sway[:, 3:]
    half = performer.shoulder_width / 2.0
    out = np.empty((n, 9, 3))
    for side, (sh, el, ha, sign) in enumerate(((2, 1, 0, -1.0), (3, 4, 5, 1.0))):
        u, fore = arm_directions(arms[:, side])
        mirror = np.array([sign, 1.0, 1.0])
        shoulder = np.array([sign * half, 0.0, 0.0])
        elbow = shoulder + performer.upper_arm * u * mirror
        hand = elbow + performer.forearm * fore * mirror
        for idx, p in ((sh, np.broadcast_to(shoulder, (n, 3))), (el, elbow), (ha, hand)):
            out[:, idx] = origin + np.einsum("nij,nj->ni", rot, p)
    out[:, 6:] = np.transpose(rot, (0, 2, 1))
    return out


@dataclass(frozen=True)
class Primitive:
    """One solid of the body, world metres.

    ``kind`` is ``"capsule"`` and
    ``"cylinder"`` (a, b = axis ends, r; the cylinder is capped flat) or
    ``"ellipsoid"`` (a = centre, axes = (3, 3) rows of semi-axis vectors).
    ``marker`` is the marker index it shows, or -1.
    """

    kind: str
    colour: tuple[int, int, int]
    a: FloatArray
    b: FloatArray | None = None
    r: float = 0.0
    axes: FloatArray | None = None
    marker: int = -1


def _unit(v: FloatArray) -> FloatArray:
    return v / max(float(np.linalg.norm(v)), 1e-12)


def _torso_axes(frame: FloatArray) -> tuple[FloatArray, FloatArray]:
    return (frame[2] + frame[3]) / 2.0, frame[6:]


def torso_primitives(performer: Performer, frame: FloatArray) -> list[Primitive]:
    """The torso, shoulders, neck, head and hair in one frame.

    Args:
        performer: the proportions.
        frame : (9, 3) float, one row of :func:`skeleton`.
    """
    mid, ax = _torso_axes(frame)
    w = performer.shoulder_width

    def at(x: float, y: float, z: float) -> FloatArray:
        return mid + x * ax[0] + y * ax[1] + z * ax[2]

    return [
        Primitive("ellipsoid", SHIRT, at(0, -0.25, -0.03), axes=np.array([0.44 * w * ax[0], 0.31 * ax[1], 0.12 * ax[2]])),
        Primitive("capsule", SHIRT, at(-0.5 * w + 0.02, -0.02, -0.02), at(0.5 * w - 0.02, -0.02, -0.02), 0.055),
        Primitive("capsule", SKIN, at(0, 0.0, -0.02), at(0, 0.1, -0.01), 0.048),
        Primitive("ellipsoid", SKIN, at(0, 0.2, 0.0), axes=np.array([0.078 * ax[0], 0.108 * ax[1], 0.092 * ax[2]])),
        Primitive("ellipsoid", HAIR, at(0, 0.226, -0.018), axes=np.array([0.084 * ax[0], 0.102 * ax[1], 0.094 * ax[2]])),
    ]


def arm_primitives(performer: Performer, frame: FloatArray, colours: list[tuple[int, int, int]]) -> list[Primitive]:
    """Both arms in one frame: sleeves, forearms, gloves, elbow and shoulder bands.

    Args:
        performer: the proportions.
        frame : (9, 3) float, one row of :func:`skeleton`.
        colours: the six marker colours (RGB) in marker order.
    """
    m = frame[:6]
    prims = []
    for sh, el, ha in ((2, 1, 0), (3, 4, 5)):
        upper = _unit(m[el] - m[sh])
        fore = _unit(m[ha] - m[el])
        prims.append(Primitive("capsule", SLEEVE, m[sh], m[el], 0.045))
        prims.append(Primitive("capsule", SKIN, m[el], m[ha] - WRIST * fore, 0.03))
        prims.append(Primitive("capsule", colours[ha], m[ha] - GLOVE[0] * fore, m[ha] + GLOVE[0] * fore, GLOVE[1],
                               marker=ha))
        elbow_axis = _unit(upper + fore)
        prims.append(Primitive("cylinder", colours[el], m[el] - 0.028 * elbow_axis, m[el] + 0.028 * elbow_axis, 0.051,
                               marker=el))
        prims.append(Primitive("cylinder", colours[sh], m[sh] - 0.035 * upper, m[sh] + 0.035 * upper, 0.062, marker=sh))
    return prims


def primitives(performer: Performer, frame: FloatArray, colours: list[tuple[int, int, int]]) -> list[Primitive]:
    """All solids of the performer in one frame: :func:`torso_primitives` then :func:`arm_primitives`."""
    return torso_primitives(performer, frame) + arm_primitives(performer, frame, colours)

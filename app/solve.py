"""Arm rotations from the six 3D markers (paper sec. 5, eqs. 14-19).

Output is what VMC streams (interface page, motion file ``bones``): local
rotations in Unity's convention, relative to the torso. Applied to a T-pose
humanoid whose other bones are at rest (rest = identity, the left arm along
Unity -X, the right arm along Unity +X), they put each arm segment along the
direction the markers give, seen in the torso frame.

Per arm, with every vector in the torso frame and in Unity coordinates,
``a`` the T-pose rest direction, ``b = X_e - X_s`` (eq. 14) and
``c = X_h - X_e`` (eq. 17), two solutions (``method``):

- ``"minimal"`` (the paper's): the upper arm turns about ``r_u = a x b``
  (eq. 15) by ``alpha = arccos(a.b / |a||b|)`` (eq. 16), the smallest
  rotation taking a onto b; the forearm by ``R(b->c)`` about ``r_f = b x c``
  (eq. 18) by ``beta`` (eq. 19), mapped into the upper arm's frame,
  ``L_lower = R_upper^-1 R(b->c) R_upper``. The directions are right but the
  upper arm's twist about its own axis is whatever the smallest rotation
  leaves, so the streamed forearm rotation is in general *not* about the
  elbow's hinge: a rig that bends its elbow only about the hinge (Mecanim's
  muscle limits, IK-constrained avatars) bends it the wrong way.
- ``"twist"`` (default): the whole rotation. The elbow is a hinge whose
  axis at rest is :data:`HINGE_AXES` (Unity +Y for the left arm, -Y for the
  right: a positive turn takes the forearm of a palm-down T-pose arm
  forward, +Z). In a frame the hinge axis is ``n = (b x c) / |b x c|``, the
  normal of the shoulder-elbow-hand plane oriented so that the elbow flexes
  the one way it can. The upper arm is the rotation taking the rest frame
  ``(a, h, a x h)`` onto ``(b, n, b x n)``; the forearm is ``R(b->c)``
  (eqs. 18-19) seen from that upper arm, ``R_upper^-1 R(b->c) R_upper``,
  which for a bent arm is the pure hinge turn about ``h`` by the flexion.

Where the arm is nearly straight (``|b x c| < STRAIGHT``) or the hand is
lost, the plane says little or nothing: the hinge axis is then the previous
frame's, carried along with the upper arm (parallel transport by the
smallest rotation from the previous ``b`` to this one), turned toward the
measured axis by a fraction ``(|b x c| / STRAIGHT)^1.5`` of the angle between
them (the forearm's rotation then keeps the direction exact with a small
part off the hinge, at most the small flexion). The twist is continuous
through a straight arm, and a hinge that has
to come round (the arm straightened, was twisted unseen, and bends again)
comes round over a few frames instead of flipping in one. With no previous
frame the hinge is the minimal rotation's, so a straight arm with no
history gets the minimal solution. :class:`ArmSolver` keeps that state
from batch to batch; only the near-straight frames need the sequential pass.

Shoulders (option): ``LeftShoulder``/``RightShoulder`` raise about the
torso's forward axis (Unity -Z for the left side, +Z for the right: outer
end up) by ``atan2(rise, SHOULDER_REACH)``, ``rise`` the shoulder marker's
height in the body frame (0 as calibrated), limited to
:data:`SHOULDER_LIMITS`. ``UpperArm`` is then local to its ``Shoulder``:
``L_upper = S^-1 R_upper``, so the arm segments still point where the
markers say.

Hands: one marker per hand shows neither forearm twist nor wrist angles;
no ``LeftHand``/``RightHand`` rotation is solved (see docs/design.md).

Missing data: a bone whose markers (or either shoulder, which the torso
frame needs) are nan, or whose segment has zero length, gets a nan
quaternion; ``LowerArm`` is nan whenever its ``UpperArm`` is. The pipeline
holds and then eases such a bone (:mod:`armcap.hold`).
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from armcap.markers import LEFT_ELBOW, LEFT_HAND, LEFT_SHOULDER, RIGHT_ELBOW, RIGHT_HAND, RIGHT_SHOULDER
from armcap.errors import ArmcapError
from armcap.protocol.unity import rotate, vector_to_unity
from armcap.types import FloatArray, Quaternion

#: The bones solved, in the order of the batch arrays.
ARM_BONES: tuple[str, ...] = ("LeftUpperArm", "LeftLowerArm", "RightUpperArm", "RightLowerArm")
#: The shoulder bones (option), after ARM_BONES in the batch arrays.
SHOULDER_BONES: tuple[str, ...] = ("LeftShoulder", "RightShoulder")
#: The arm solutions (see the module docstring).
METHODS: tuple[str, ...] = ("twist", "minimal")


class SolveError(ArmcapError):
    """An arm solver asked for something it does not do (an unknown method)."""


#: (from, to) marker of each bone's segment, ARM_BONES order.
SEGMENTS: tuple[tuple[int, int], ...] = (
    (LEFT_SHOULDER, LEFT_ELBOW),
    (LEFT_ELBOW, LEFT_HAND),
    (RIGHT_SHOULDER, RIGHT_ELBOW),
    (RIGHT_ELBOW, RIGHT_HAND),
)

#: (4, 3) float: each bone's T-pose direction in Unity coordinates.
REST_DIRECTIONS: FloatArray = np.array([[-1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
REST_DIRECTIONS.setflags(write=False)
#: (2, 3) float: each elbow's hinge axis at rest (left, right arm), Unity coordinates, in the upper
#: arm's frame. A positive turn about it takes a palm-down T-pose forearm forward (+Z): left +Y, right -Y.
HINGE_AXES: FloatArray = np.array([[0.0, 1.0, 0.0], [0.0, -1.0, 0.0]])
HINGE_AXES.setflags(write=False)
#: (2, 3) float: the axis each shoulder bone raises about (left -Z, right +Z: outer end up).
SHOULDER_AXES: FloatArray = np.array([[0.0, 0.0, -1.0], [0.0, 0.0, 1.0]])
SHOULDER_AXES.setflags(write=False)
#: Body units the shoulder markers may be apart for a torso frame (calibrated: 100). Further
#: off, one of them is on the wrong blob, and every arm rotation would be wrong with it.
SHOULDER_WIDTHS = (60.0, 140.0)
#: Body units from the midline to a shoulder marker: the lever a shoulder's rise turns.
SHOULDER_REACH = 50.0
#: Degrees the shoulder bones may turn (down, up).
SHOULDER_LIMITS = (-20.0, 35.0)
#: sin(flexion) below which an arm counts as near straight (its hinge carried from the last frame).
STRAIGHT = float(np.sin(np.radians(25.0)))
#: How fast a near-straight hinge turns to the measured one: the fraction (|b x c| / STRAIGHT) ** _POWER
#: of the angle a frame (1.5: marker noise on a straight arm hardly twists it, a slow bend is followed).
_POWER = 1.5

_UP = np.array([0.0, 1.0, 0.0])
_IDENTITY = np.array([0.0, 0.0, 0.0, 1.0])
#: Segments shorter than this (body units; the shoulder width is 100) count as missing.
MIN_SEGMENT = 1e-6
#: |q| of the unnormalised half-vector quaternion below which two unit
#: vectors count as exactly opposite (2 (1 + cos) < 1e-16: within ~1e-8 rad).
_OPPOSITE = 1e-8


def _points(points: npt.ArrayLike) -> FloatArray:
    arr = np.asarray(points, dtype=np.float64)
    if arr.ndim < 2 or arr.shape[-2:] != (6, 3):
        raise ValueError(f"points must have shape (..., 6, 3), got {arr.shape}")
    return arr


def _unit(v: FloatArray, min_norm: float = MIN_SEGMENT) -> FloatArray:
    """Normalise the last axis; nan where the norm is below ``min_norm`` or nan."""
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(n >= min_norm, v / n, np.nan)


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """Cross product over the last axis (np.cross costs more than the arithmetic here)."""
    a, b = np.broadcast_arrays(a, b)
    return np.stack(
        [
            a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
            a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
            a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0],
        ],
        axis=-1,
    )


def quaternion_multiply(q1: npt.ArrayLike, q2: npt.ArrayLike) -> FloatArray:
    """Hamilton product ``q1 q2`` of ``(..., 4)`` ``(x, y, z, w)`` quaternions (rotate by q2, then q1)."""
    a = np.asarray(q1, dtype=np.float64)
    b = np.asarray(q2, dtype=np.float64)
    av, aw = a[..., :3], a[..., 3:]
    bv, bw = b[..., :3], b[..., 3:]
    vec = aw * bv + bw * av + _cross(av, bv)
    w = aw * bw - np.sum(av * bv, axis=-1, keepdims=True)
    return np.concatenate([vec, w], axis=-1)


def quaternion_conjugate(q: npt.ArrayLike) -> FloatArray:
    """The inverse of unit quaternions ``(..., 4)``."""
    return np.asarray(q, dtype=np.float64) * np.array([-1.0, -1.0, -1.0, 1.0])


def rotation_between(a: npt.ArrayLike, b: npt.ArrayLike, opposite_axis: npt.ArrayLike = _UP) -> FloatArray:
    """Smallest rotation taking direction a onto direction b (eqs. 15-16 / 18-19).

    Args:
        a: (..., 3) float, nonzero.
        b: (..., 3) float, nonzero.
        opposite_axis: (..., 3) float perpendicular to a, the axis used
            when b is exactly opposite to a.

    Returns:
        (..., 4) unit quaternion ``(x, y, z, w)`` with ``w >= 0``; nan where a
        or b is nan or zero.
    """
    ua, ub = _unit(np.asarray(a, dtype=np.float64)), _unit(np.asarray(b, dtype=np.float64))
    q = np.concatenate([_cross(ua, ub), 1.0 + np.sum(ua * ub, axis=-1, keepdims=True)], axis=-1)
    norm = np.linalg.norm(q, axis=-1, keepdims=True)
    axis = _unit(np.broadcast_to(np.asarray(opposite_axis, dtype=np.float64), q[..., :3].shape), 0.0)
    flipped = np.concatenate([axis, np.zeros(axis.shape[:-1] + (1,))], axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(norm < _OPPOSITE, flipped, q / norm)


def torso_frame(points: npt.ArrayLike) -> FloatArray:
    """The torso axes in the body frame (interface page, motion file ``bones``).

    +X from the right to the left shoulder marker, +Y the body frame's up made
    perpendicular to X, +Z = X x Y.

    Args:
        points: (..., 6, 3) float, body-frame markers in MARKERS order.

    Returns:
        (..., 3, 3) rotation whose columns are the torso's X, Y, Z; nan when a
        shoulder is nan, the shoulder line is vertical, or the shoulders are
        not :data:`SHOULDER_WIDTHS` apart (a marker on the wrong blob: the
        calibrated width is 100).
    """
    p = _points(points)
    line = p[..., LEFT_SHOULDER, :] - p[..., RIGHT_SHOULDER, :]
    width = np.linalg.norm(line, axis=-1, keepdims=True)
    with np.errstate(invalid="ignore"):
        line = np.where((width >= SHOULDER_WIDTHS[0]) & (width <= SHOULDER_WIDTHS[1]), line, np.nan)
    x = _unit(line)
    y = _unit(_UP - np.sum(x * _UP, axis=-1, keepdims=True) * x)
    frame = np.stack([x, y, _cross(x, y)], axis=-1)
    return np.where(np.isfinite(frame).all(axis=(-2, -1), keepdims=True), frame, np.nan)


def segment_directions(points: npt.ArrayLike) -> FloatArray:
    """Unit direction of each arm segment in the torso frame, Unity coordinates.

    Args:
        points: (..., 6, 3) float, body-frame markers in MARKERS order.

    Returns:
        (..., 4, 3) float in ARM_BONES order (segments of :data:`SEGMENTS`);
        nan where a marker or shoulder is missing or a segment has no length.
    """
    p = _points(points)
    frame = torso_frame(p)  # (..., 3, 3)
    seg = np.stack([p[..., j, :] - p[..., i, :] for i, j in SEGMENTS], axis=-2)  # eqs. 14, 17
    in_torso = np.einsum("...ji,...bj->...bi", frame, seg)  # R^T d per bone
    return vector_to_unity(_unit(in_torso))


def bone_directions(quats: npt.ArrayLike) -> FloatArray:
    """Where solved rotations put each segment (forward kinematics on the T-pose rig).

    Args:
        quats: (..., 4, 4) float in ARM_BONES order, or (..., 6, 4) with the
            shoulder bones after them, local rotations as solved.

    Returns:
        (..., 4, 3) float unit directions in the torso frame, Unity coordinates.
    """
    q = np.asarray(quats, dtype=np.float64)
    if q.shape[-1] != 4 or q.ndim < 2 or q.shape[-2] not in (4, 6):
        raise ValueError(f"quats must have shape (..., 4, 4) or (..., 6, 4), got {q.shape}")
    upper = q[..., 0:4:2, :]
    if q.shape[-2] == 6:
        upper = quaternion_multiply(q[..., 4:6, :], upper)
    lower_global = quaternion_multiply(upper, q[..., 1:4:2, :])
    glob = np.stack([upper[..., 0, :], lower_global[..., 0, :], upper[..., 1, :], lower_global[..., 1, :]], axis=-2)
    return rotate(glob, REST_DIRECTIONS)


def _positive_w(q: FloatArray) -> FloatArray:
    return np.where(q[..., 3:] < 0, -q, q)


def hinge_rotation(quats: npt.ArrayLike, axis: npt.ArrayLike) -> FloatArray:
    """The part of rotations that turns about ``axis`` (swing-twist decomposition).

    ``q = q_swing q_twist`` with ``q_twist`` about ``axis``: what a rig keeps
    of a streamed forearm rotation when its elbow bends only about its hinge
    (the rest, swing about any other axis, is dropped).

    Args:
        quats: (..., 4) float ``(x, y, z, w)`` unit quaternions.
        axis: (..., 3) float unit axis (broadcast).

    Returns:
        (..., 4) float unit quaternion about ``axis`` with ``w >= 0``; the
        identity where ``q`` has no part about ``axis`` (a 180-degree swing).
    """
    q = np.asarray(quats, dtype=np.float64)
    ax = np.broadcast_to(np.asarray(axis, dtype=np.float64), q[..., :3].shape)
    proj = np.sum(q[..., :3] * ax, axis=-1, keepdims=True)
    t = np.concatenate([proj * ax, q[..., 3:]], axis=-1)
    norm = np.linalg.norm(t, axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = np.where(norm > 1e-12, t / norm, _IDENTITY)
    return _positive_w(out)


def shoulder_rotations(points: npt.ArrayLike) -> FloatArray:
    """``LeftShoulder`` and ``RightShoulder`` from the shoulder markers' rise (option).

    Args:
        points: (..., 6, 3) float, body-frame markers in MARKERS order.

    Returns:
        (..., 2, 4) float quaternions (left, right), Unity convention, local to
        the torso: each shoulder turned about the torso's forward axis, outer
        end up, by ``atan2(rise, SHOULDER_REACH)`` within SHOULDER_LIMITS;
        nan where the torso frame is.
    """
    p = _points(points)
    rise = p[..., [LEFT_SHOULDER, RIGHT_SHOULDER], 1]
    lo, hi = np.radians(SHOULDER_LIMITS)
    theta = np.clip(np.arctan2(rise, SHOULDER_REACH), lo, hi)
    theta = np.where(np.isfinite(torso_frame(p)[..., :1, 0]), theta, np.nan)
    half = theta[..., None] / 2.0
    return np.concatenate([SHOULDER_AXES * np.sin(half), np.cos(half)], axis=-1)


Vec = tuple[float, float, float]


def _dot(a: Vec, b: Vec) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _crs(a: Vec, b: Vec) -> Vec:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _carry(prev_h: Vec, prev_b: Vec, b: Vec, m: Vec, s: float, fallback: Vec) -> Vec:
    """The hinge of a near-straight arm (module docstring): the previous hinge carried to ``b``, turned toward ``m``.

    Plain floats: this runs once per near-straight frame and arm, where numpy's
    call overhead on 3-vectors would cost more than the arithmetic.
    """
    t: Vec = fallback
    if math.isfinite(prev_h[0]):
        c = _dot(prev_b, b)
        v = prev_h
        if c > -0.999:  # smallest rotation prev_b -> b (Rodrigues with k = prev_b x b unnormalised)
            k = _crs(prev_b, b)
            kv, f = _crs(k, v), _dot(k, v) / (1.0 + c)
            v = (v[0] * c + kv[0] + k[0] * f, v[1] * c + kv[1] + k[1] * f, v[2] * c + kv[2] + k[2] * f)
        d = _dot(v, b)
        v = (v[0] - d * b[0], v[1] - d * b[1], v[2] - d * b[2])
        norm = math.sqrt(_dot(v, v))
        if norm > 1e-6:
            t = (v[0] / norm, v[1] / norm, v[2] / norm)
    if s > 0.0:
        u = (m[0] / s, m[1] / s, m[2] / s)
        delta = math.atan2(_dot(_crs(t, u), b), _dot(t, u)) * (s / STRAIGHT) ** _POWER
        cd, sd = math.cos(delta), math.sin(delta)
        bt = _crs(b, t)
        t = (t[0] * cd + bt[0] * sd, t[1] * cd + bt[1] * sd, t[2] * cd + bt[2] * sd)
    norm = math.sqrt(_dot(t, t))
    return (t[0] / norm, t[1] / norm, t[2] / norm)


class ArmSolver:
    """Arm rotations frame after frame, keeping each elbow's hinge continuous.

    Args:
        method: ``"twist"`` (the whole rotation, elbow a hinge; default) or
            ``"minimal"`` (the paper's eqs. 15-19, twist left free).
        shoulders: also solve ``LeftShoulder``/``RightShoulder``; ``UpperArm``
            is then local to them.

    Raises:
        SolveError: for an unknown method.
    """

    def __init__(self, method: str = "twist", *, shoulders: bool = False) -> None:
        if method not in METHODS:
            raise SolveError(f"unknown arm solution {method!r}; known: {', '.join(METHODS)}")
        self.method = method
        self.shoulders = bool(shoulders)
        self.reset()

    @property
    def bones(self) -> tuple[str, ...]:
        """Bone names of the solved arrays' second-last axis."""
        return ARM_BONES + SHOULDER_BONES if self.shoulders else ARM_BONES

    def reset(self) -> None:
        """Forget the previous frames' hinge axes."""
        self._hinge = np.full((2, 3), np.nan)  # last hinge axis of each arm, torso frame, Unity
        self._dir = np.full((2, 3), np.nan)    # the upper-arm direction it went with

    def solve(self, points: npt.ArrayLike) -> FloatArray:
        """Solve frames in time order (continuing from the previous call).

        Args:
            points: (n, 6, 3) float, body-frame markers in MARKERS order, nan = missing.

        Returns:
            (n, k, 4) float ``(x, y, z, w)`` quaternions, ``w >= 0``, in
            :attr:`bones` order (k = 4, or 6 with shoulders), Unity
            convention, relative to the torso; nan where not solvable.

        Raises:
            ValueError: when points is not (n, 6, 3).
        """
        p = _points(points)
        if p.ndim != 3:
            raise ValueError(f"points must have shape (n, 6, 3), got {p.shape}")
        d = segment_directions(p)  # (n, 4, 3): a->b for upper arms, b->c for forearms
        b, c = d[:, 0::2, :], d[:, 1::2, :]  # (n, 2, 3): left arm, right arm
        a = np.broadcast_to(REST_DIRECTIONS[0::2], b.shape)
        q_swing = rotation_between(a, b, _UP)  # eqs. 14-16
        if self.method == "minimal":
            q_u, q_l = q_swing, self._minimal_lower(q_swing, b, c)
        else:
            q_u, q_l = self._twist(q_swing, b, c)
        n = len(p)
        q = np.empty((n, len(self.bones), 4))
        if self.shoulders:
            q_s = shoulder_rotations(p)  # (n, 2, 4)
            q_u = quaternion_multiply(quaternion_conjugate(q_s), q_u)
            q[:, 4:6] = _positive_w(q_s)
        q[:, 0:4:2] = _positive_w(q_u)
        q[:, 1:4:2] = _positive_w(q_l)
        return q

    @staticmethod
    def _minimal_lower(q_u: FloatArray, b: FloatArray, c: FloatArray) -> FloatArray:
        safe_u = np.where(np.isfinite(q_u).all(axis=-1, keepdims=True), q_u, _IDENTITY)
        hinge = rotate(safe_u, _UP)  # the upper arm's up: perpendicular to b
        q_bc = rotation_between(b, c, hinge)  # eqs. 17-19, in the torso frame
        q_l = quaternion_multiply(quaternion_multiply(quaternion_conjugate(q_u), q_bc), q_u)
        return q_l / np.linalg.norm(q_l, axis=-1, keepdims=True)

    def _twist(self, q_swing: FloatArray, b: FloatArray, c: FloatArray) -> tuple[FloatArray, FloatArray]:
        m = _cross(b, c)  # (n, 2, 3): |m| = sin(flexion)
        s = np.linalg.norm(m, axis=-1)
        with np.errstate(invalid="ignore", divide="ignore"):
            hinge = np.where((s >= STRAIGHT)[..., None], m / s[..., None], np.nan)
        safe = np.where(np.isfinite(q_swing).all(axis=-1, keepdims=True), q_swing, _IDENTITY)
        swung = rotate(safe, HINGE_AXES)  # the minimal rotation's hinge, perpendicular to b
        self._continue(b, m, s, hinge, swung)
        # The upper arm: the swing a -> b, then a turn about b taking the swung
        # hinge onto the hinge; i.e. the rotation (a, h, a x h) -> (b, n, b x n).
        with np.errstate(invalid="ignore"):
            phi = np.arctan2(np.sum(_cross(swung, hinge) * b, axis=-1), np.sum(swung * hinge, axis=-1))
        half = phi[..., None] / 2.0
        q_u = quaternion_multiply(np.concatenate([b * np.sin(half), np.cos(half)], axis=-1), q_swing)
        # The forearm: R(b->c) seen from the upper arm. Where the hinge is the
        # plane's normal (the arm bent) this is the pure hinge turn about h
        # by the flexion; near straight it keeps the direction exact.
        q_bc = rotation_between(b, c, np.where(np.isfinite(hinge), hinge, swung))
        q_l = quaternion_multiply(quaternion_multiply(quaternion_conjugate(q_u), q_bc), q_u)
        return q_u, q_l / np.linalg.norm(q_l, axis=-1, keepdims=True)

    def _continue(self, b: FloatArray, m: FloatArray, s: FloatArray, hinge: FloatArray, fallback: FloatArray) -> None:
        """Fill ``hinge`` (n, 2, 3) in place where the arm is near straight or the hand lost."""
        valid = np.isfinite(b).all(axis=-1)  # (n, 2)
        need = valid & ~(s >= STRAIGHT)
        n = len(b)
        for k in range(2):
            last = np.flatnonzero(valid[:, k])
            if not len(last):
                continue
            if need[:, k].any():
                prev_h: Vec = tuple(self._hinge[k])  # type: ignore[assignment]
                prev_b: Vec = tuple(self._dir[k])  # type: ignore[assignment]
                rows_b, rows_m, rows_h = b[:, k].tolist(), m[:, k].tolist(), hinge[:, k].tolist()
                rows_s, rows_f = s[:, k].tolist(), fallback[:, k].tolist()
                ok, todo = valid[:, k].tolist(), need[:, k].tolist()
                for i in range(n):
                    if not ok[i]:
                        continue
                    if todo[i]:
                        si = rows_s[i] if math.isfinite(rows_s[i]) else 0.0
                        h = _carry(prev_h, prev_b, tuple(rows_b[i]), tuple(rows_m[i]), si, tuple(rows_f[i]))
                        hinge[i, k] = h
                    else:
                        h = tuple(rows_h[i])  # type: ignore[assignment]
                    prev_h, prev_b = h, tuple(rows_b[i])  # type: ignore[assignment]
            j = last[-1]
            self._hinge[k], self._dir[k] = hinge[j, k], b[j, k]


def solve_arms_batch(points: npt.ArrayLike, method: str = "twist", *, shoulders: bool = False) -> FloatArray:
    """Arm rotations of many frames, in time order, from no previous frame.

    Args:
        points: (n, 6, 3) float (or any (..., 6, 3), taken in C order as
            time), body-frame markers in MARKERS order, nan = missing.
        method: ``"twist"`` or ``"minimal"`` (see the module docstring).
        shoulders: also solve the shoulder bones.

    Returns:
        (..., k, 4) float: one ``(x, y, z, w)`` quaternion (``w >= 0``) per
        bone in ARM_BONES (+ SHOULDER_BONES) order, Unity convention,
        relative to the torso; ``LowerArm`` local to its ``UpperArm``
        (``UpperArm`` local to its ``Shoulder`` with shoulders); nan where
        not solvable.

    Raises:
        SolveError: for an unknown method.
    """
    p = _points(points)
    solver = ArmSolver(method, shoulders=shoulders)
    q = solver.solve(p.reshape(-1, 6, 3))
    return q.reshape(p.shape[:-2] + q.shape[-2:])


def solve_arms(points: npt.ArrayLike, method: str = "twist", *, shoulders: bool = False) -> dict[str, Quaternion]:
    """Arm rotations of one frame, as VMC streams them.

    Args:
        points: (6, 3) float, body-frame markers in MARKERS order, nan = missing.
        method: ``"twist"`` or ``"minimal"``.
        shoulders: also solve the shoulder bones.

    Returns:
        bone name -> (4,) quaternion ``(x, y, z, w)``; nan quaternions for a
        bone that cannot be solved (the pipeline holds, then eases it).

    Raises:
        ValueError: when points is not (6, 3).
        SolveError: for an unknown method.
    """
    p = np.asarray(points, dtype=np.float64)
    if p.shape != (6, 3):
        raise ValueError(f"points must have shape (6, 3), got {p.shape}")
    solver = ArmSolver(method, shoulders=shoulders)
    q = solver.solve(p[None])[0]
    return {name: q[i].copy() for i, name in enumerate(solver.bones)}


def elbow_angle(points: npt.ArrayLike) -> FloatArray:
    """Angle at each elbow, degrees: 180 = straight arm, 90 = bent square.

    The angle between elbow->shoulder and elbow->hand, the measure of the
    paper's sec. 6.2 accuracy check (three reconstructed points, ideal 90 and
    180 degrees).

    Args:
        points: (..., 6, 3) float, body-frame markers in MARKERS order.

    Returns:
        (..., 2) float in CHAINS order (right arm, left arm); nan where a
        marker is missing or a segment has no length.
    """
    p = _points(points)
    out = []
    for s, e, h in ((RIGHT_SHOULDER, RIGHT_ELBOW, RIGHT_HAND), (LEFT_SHOULDER, LEFT_ELBOW, LEFT_HAND)):
        u = _unit(p[..., s, :] - p[..., e, :])
        v = _unit(p[..., h, :] - p[..., e, :])
        out.append(np.degrees(np.arctan2(np.linalg.norm(_cross(u, v), axis=-1), np.sum(u * v, axis=-1))))
    return np.stack(out, axis=-1)

"""Arm rotations from the six 3D markers (paper sec. 5, eqs. 14-19).

Output is what VMC streams (interface page, motion file ``bones``): local
rotations in Unity's convention, relative to the torso. Applied to a T-pose
humanoid whose other bones are at rest (rest = identity, the left arm along
Unity -X, the right arm along Unity +X), they put each arm segment along the
direction the markers give, seen in the torso frame.

The torso frame, the segment directions and the forward kinematics that
check a solution are :mod:`armcap.kinematics`; the quaternion arithmetic is
:mod:`armcap.quaternions`.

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

from armcap.errors import ArmcapError
from armcap.kinematics import (ARM_BONES, MIN_SEGMENT, REST_DIRECTIONS, SEGMENTS, SHOULDER_WIDTHS, UP, as_markers,
                               bone_directions, elbow_angle, segment_directions, torso_frame)
from armcap.markers import LEFT_SHOULDER, RIGHT_SHOULDER
from armcap.protocol.unity import rotate
from armcap.quaternions import (IDENTITY, cross, hinge_rotation, positive_w, quaternion_conjugate, quaternion_multiply,
                                rotation_between)
from armcap.types import FloatArray, Quaternion

#: The shoulder bones (option), after ARM_BONES in the batch arrays.
SHOULDER_BONES: tuple[str, ...] = ("LeftShoulder", "RightShoulder")
#: The arm solutions (see the module docstring).
METHODS: tuple[str, ...] = ("twist", "minimal")


class SolveError(ArmcapError):
    """An arm solver asked for something it does not do (an unknown method)."""


#: (2, 3) float: each elbow's hinge axis at rest (left, right arm), Unity coordinates, in the upper
#: arm's frame. A positive turn about it takes a palm-down T-pose forearm forward (+Z): left +Y, right -Y.
HINGE_AXES: FloatArray = np.array([[0.0, 1.0, 0.0], [0.0, -1.0, 0.0]])
HINGE_AXES.setflags(write=False)
#: (2, 3) float: the axis each shoulder bone raises about (left -Z, right +Z: outer end up).
SHOULDER_AXES: FloatArray = np.array([[0.0, 0.0, -1.0], [0.0, 0.0, 1.0]])
SHOULDER_AXES.setflags(write=False)
#: Body units from the midline to a shoulder marker: the lever a shoulder's rise turns.
SHOULDER_REACH = 50.0
#: Degrees the shoulder bones may turn (down, up).
SHOULDER_LIMITS = (-20.0, 35.0)
#: sin(flexion) below which an arm counts as near straight (its hinge carried from the last frame).
STRAIGHT = float(np.sin(np.radians(25.0)))
#: How fast a near-straight hinge turns to the measured one: the fraction (|b x c| / STRAIGHT) ** _POWER
#: of the angle a frame (1.5: marker noise on a straight arm hardly twists it, a slow bend is followed).
_POWER = 1.5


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
    p = as_markers(points)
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
        p = as_markers(points)
        if p.ndim != 3:
            raise ValueError(f"points must have shape (n, 6, 3), got {p.shape}")
        d = segment_directions(p)  # (n, 4, 3): a->b for upper arms, b->c for forearms
        b, c = d[:, 0::2, :], d[:, 1::2, :]  # (n, 2, 3): left arm, right arm
        a = np.broadcast_to(REST_DIRECTIONS[0::2], b.shape)
        q_swing = rotation_between(a, b, UP)  # eqs. 14-16
        if self.method == "minimal":
            q_u, q_l = q_swing, self._minimal_lower(q_swing, b, c)
        else:
            q_u, q_l = self._twist(q_swing, b, c)
        n = len(p)
        q = np.empty((n, len(self.bones), 4))
        if self.shoulders:
            q_s = shoulder_rotations(p)  # (n, 2, 4)
            q_u = quaternion_multiply(quaternion_conjugate(q_s), q_u)
            q[:, 4:6] = positive_w(q_s)
        q[:, 0:4:2] = positive_w(q_u)
        q[:, 1:4:2] = positive_w(q_l)
        return q

    @staticmethod
    def _minimal_lower(q_u: FloatArray, b: FloatArray, c: FloatArray) -> FloatArray:
        safe_u = np.where(np.isfinite(q_u).all(axis=-1, keepdims=True), q_u, IDENTITY)
        hinge = rotate(safe_u, UP)  # the upper arm's up: perpendicular to b
        q_bc = rotation_between(b, c, hinge)  # eqs. 17-19, in the torso frame
        q_l = quaternion_multiply(quaternion_multiply(quaternion_conjugate(q_u), q_bc), q_u)
        return q_l / np.linalg.norm(q_l, axis=-1, keepdims=True)

    def _twist(self, q_swing: FloatArray, b: FloatArray, c: FloatArray) -> tuple[FloatArray, FloatArray]:
        m = cross(b, c)  # (n, 2, 3): |m| = sin(flexion)
        s = np.linalg.norm(m, axis=-1)
        with np.errstate(invalid="ignore", divide="ignore"):
            hinge = np.where((s >= STRAIGHT)[..., None], m / s[..., None], np.nan)
        safe = np.where(np.isfinite(q_swing).all(axis=-1, keepdims=True), q_swing, IDENTITY)
        swung = rotate(safe, HINGE_AXES)  # the minimal rotation's hinge, perpendicular to b
        self._continue(b, m, s, hinge, swung)
        # The upper arm: the swing a -> b, then a turn about b taking the swung
        # hinge onto the hinge; i.e. the rotation (a, h, a x h) -> (b, n, b x n).
        with np.errstate(invalid="ignore"):
            phi = np.arctan2(np.sum(cross(swung, hinge) * b, axis=-1), np.sum(swung * hinge, axis=-1))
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
    p = as_markers(points)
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


__all__ = [
    "ARM_BONES", "HINGE_AXES", "METHODS", "MIN_SEGMENT", "REST_DIRECTIONS", "SEGMENTS", "SHOULDER_AXES", "SHOULDER_BONES",
    "SHOULDER_LIMITS", "SHOULDER_REACH", "SHOULDER_WIDTHS", "STRAIGHT", "ArmSolver", "SolveError", "bone_directions",
    "elbow_angle", "hinge_rotation", "quaternion_conjugate", "quaternion_multiply", "rotation_between",
    "segment_directions", "shoulder_rotations", "solve_arms", "solve_arms_batch", "torso_frame",
]

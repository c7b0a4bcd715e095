"""Where a camera sees an elbow band: toward the outside of the bend.

A band is a short ring round the arm. At a bent elbow, the upper arm and
the forearm leaving the joint hide the band's inner side, in the crook, and
what a camera sees of the band is centred toward the outside of the bend,
less where that outside faces the camera. The tracker centres a blob on the
smallest circle round it (:func:`armcap.refine.blob_centre`), which the
band's outline mostly keeps where the limbs cross it, so what is left is
small (0.8 body units off the joint at a right angle, with :data:`ELBOW`);
it was 3.2 units, and a 90-degree elbow read 4.4-5.4 degrees too bent in the
paper's angle check (sec. 6.2), when blobs were centred on their centroids.
Triangulated as it is, that centre makes a bent elbow look more bent, and
the segments meeting there turn with it.

The shift is modelled in 3D, per camera, with two constant coefficients
(body units):

    c0 g o + c1 g (o.v) o

(``u``, ``f``: unit directions from the elbow to the shoulder and to the
hand; ``o = -(u + f) / |u + f|``, the outside of the bend; ``g = 1 + u.f``,
the bend, 0 straight and 1 at a right angle; ``v``: unit direction from the
elbow to the camera: the outside facing a camera shows less of the shift).
A straight arm's band, a shoulder band and a glove are taken at their
joints. The coefficients, :data:`ELBOW`, are what bands of 5 cm radius on
an average arm give: the least squares fit of each elbow band's tracked
point minus its joint's true image point, on simulated sessions no
benchmark scores (``python benchmarks/bench_markers.py --bands``: 1.23 ->
0.95 px RMS). The terms use directions alone, so any world frame whose unit
is the body frame's will do.

Pure numpy.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from armcap.markers import CHAINS, MARKERS
from armcap.types import FloatArray, check_shape

__all__ = ["ELBOW", "band_shift", "band_terms", "seen_points"]

#: Elbow band coefficients, body units: outside of the bend, outside of the bend facing the camera.
ELBOW: FloatArray = np.array([0.83, -1.98])
ELBOW.setflags(write=False)


def _unit(v: FloatArray) -> FloatArray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-9)


def band_terms(chain: npt.ArrayLike, centres: npt.ArrayLike) -> FloatArray:
    """The model's terms, per unit coefficient, for the elbow bands of k arms.

    Args:
        chain : (k, 3, 3) float, shoulder, elbow and hand joints of k arms.
        centres : (c, 3) float, the cameras' optical centres, same frame.

    Returns:
        (k, c, 2, 3) float: for each camera and term, the 3D shift one body
        unit of its coefficient makes.

    Raises:
        ValueError: on arrays of the wrong shape.
    """
    x = np.asarray(chain, dtype=np.float64)
    cam = np.asarray(centres, dtype=np.float64)
    check_shape(x, (None, 3, 3), "chain")
    check_shape(cam, (None, 3), "centres")
    elbow = x[:, 1, None]  # (k, 1, 3): broadcast over cameras
    u, f = _unit(x[:, 0, None] - elbow), _unit(x[:, 2, None] - elbow)
    out, bend = -_unit(u + f), 1.0 + np.sum(u * f, axis=-1, keepdims=True)
    facing = np.sum(out * _unit(cam[None] - elbow), axis=-1, keepdims=True)  # (k, c, 1)
    outside = np.broadcast_to(bend * out, facing.shape[:2] + (3,))  # the same for every camera
    return np.stack([outside, bend * facing * out], axis=2)


def band_shift(chain: npt.ArrayLike, centres: npt.ArrayLike) -> FloatArray:
    """Where each camera sees each marker of k arms, relative to its joint.

    Args:
        chain : (k, 3, 3) float, shoulder, elbow and hand joints of k arms.
        centres : (c, 3) float, the cameras' optical centres, same frame.

    Returns:
        (k, 3, c, 3) float: seen point minus joint for shoulder, elbow and
        hand (the shoulder's and the hand's zero), body units.

    Raises:
        ValueError: on arrays of the wrong shape.
    """
    terms = band_terms(chain, centres)
    out = np.zeros((terms.shape[0], 3) + terms.shape[1:2] + (3,))
    out[:, 1] = np.einsum("kcja,j->kca", terms, ELBOW)
    return out


def seen_points(points: npt.ArrayLike, centres: npt.ArrayLike) -> FloatArray:
    """Where each camera sees each marker of n frames of joints.

    Args:
        points : (n, 6, 3) float, the markers' joints, nan where unknown.
        centres : (c, 3) float, the cameras' optical centres, same frame.

    Returns:
        (n, c, 6, 3) float: the seen points; an elbow at its joint where its
        arm is not all known.

    Raises:
        ValueError: on arrays of the wrong shape.
    """
    x = np.asarray(points, dtype=np.float64)
    cam = np.asarray(centres, dtype=np.float64)
    check_shape(x, (None, len(MARKERS), 3), "points")
    check_shape(cam, (None, 3), "centres")
    out = np.repeat(x[:, None], cam.shape[0], axis=1)
    for chain in CHAINS:
        joints = x[:, list(chain)]  # (n, 3, 3)
        ok = np.isfinite(joints).all(axis=(1, 2))
        if ok.any():
            out[np.flatnonzero(ok), :, chain[1]] += band_shift(joints[ok], cam)[:, 1]
    return out

"""Same-coloured markers put back under their own names, using both cameras.

Two markers of one colour look alike to a camera, so its tracker can follow
the wrong one (the method paper's sec. 3.3 failure). The other camera tells:
a marker's two image points must lie on each other's epipolar lines. For each
shared-colour pair, the as-tracked correspondences and the crossed ones are
compared by their epipolar distance; when only the crossed ones agree, one
camera has the pair swapped. Which camera is decided in 3D: the crossed
correspondences triangulate to two points, and the labelling whose points sit
at the body's segment lengths from their neighbours (shoulder width 100,
upper arm and forearm 75) wins; where no neighbour is seen, the one that
keeps each marker nearer to where it was.

Pure numpy; the pipeline applies the swaps to the tracker.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import numpy.typing as npt

from .calibration.triangulate import project_all, triangulate
from .markers import CHAINS
from .types import FloatArray, check_shape

#: Correspondences whose epipolar distance is below this agree, px.
AGREE_PX = 6.0
#: As-tracked correspondences this many times AGREE_PX apart are wrong.
SWAP_RATIO = 3.0
#: A relabelled marker may be at most this far (body units) from where it was.
MAX_JUMP = 25.0


def projection_matrix(p: npt.ArrayLike) -> FloatArray:
    """The 3x4 matrix of a DLT's p1..p11 (eqs. 6-7, p12 = 1)."""
    p = np.asarray(p, dtype=np.float64)
    return np.append(p, 1.0).reshape(3, 4)


def fundamental(p_left: npt.ArrayLike, p_right: npt.ArrayLike) -> FloatArray:
    """The fundamental matrix ``F`` of two DLT cameras: ``x_right^T F x_left = 0``.

    Args:
        p_left, p_right : (11,) float DLT parameters.

    Returns:
        (3, 3) float, scaled to unit Frobenius norm.
    """
    a, b = projection_matrix(p_left), projection_matrix(p_right)
    centre = np.linalg.svd(a)[2][-1]  # the left camera's centre: a @ centre = 0
    e = b @ centre
    ex = np.array([[0.0, -e[2], e[1]], [e[2], 0.0, -e[0]], [-e[1], e[0], 0.0]])
    f = ex @ b @ np.linalg.pinv(a)
    return f / np.linalg.norm(f)


def epipolar_distance(f: FloatArray, left: npt.ArrayLike, right: npt.ArrayLike) -> FloatArray:
    """Symmetric epipolar distance in pixels of point pairs ``(..., 2)``; nan where either is nan."""
    x1 = np.concatenate([np.asarray(left, float), np.ones(np.shape(left)[:-1] + (1,))], axis=-1)
    x2 = np.concatenate([np.asarray(right, float), np.ones(np.shape(right)[:-1] + (1,))], axis=-1)
    l2 = x1 @ f.T  # epipolar lines in the right image
    l1 = x2 @ f  # ... in the left image
    r = np.abs(np.sum(x2 * l2, axis=-1))
    return 0.5 * (r / np.hypot(l2[..., 0], l2[..., 1]) + r / np.hypot(l1[..., 0], l1[..., 1]))


#: Body segments (marker, marker, nominal length in body units): the shoulders, then each arm.
SEGMENTS = ((CHAINS[0][0], CHAINS[1][0], 100.0),) + tuple(
    seg for shoulder, elbow, hand in CHAINS for seg in ((shoulder, elbow, 75.0), (elbow, hand, 75.0)))


def _chain_cost(candidates: dict[int, FloatArray], current: FloatArray) -> float:
    """How far a labelling puts markers from their neighbours' nominal distances.

    Args:
        candidates: marker -> its (3,) position under the labelling.
        current : (6, 3) float, this frame's triangulated markers (nan = unknown).

    Returns:
        the mean absolute length error of the segments touching the
        candidates, nan where no such segment can be measured.
    """
    pos = current.copy()
    for m, x in candidates.items():
        pos[m] = x
    errs = [abs(np.linalg.norm(pos[a] - pos[b]) - length) for a, b, length in SEGMENTS
            if (a in candidates or b in candidates) and np.isfinite(pos[[a, b]]).all()]
    return float(np.mean(errs)) if errs else float("nan")


def find_swaps(
    params: FloatArray,
    f: FloatArray,
    points: FloatArray,
    previous: FloatArray,
    pairs: Sequence[tuple[int, int]],
) -> list[tuple[int, int, int]]:
    """Which camera has which shared-colour pair swapped.

    Args:
        params : (2, 11) float, the two cameras' DLTs.
        f : (3, 3) float, their fundamental matrix (:func:`fundamental`).
        points : (2, 6, 2) float, this frame's tracked points, nan = lost.
        previous : (6, 3) float, each marker's last known body-frame position
            (nan = unknown), used where no neighbour is seen.
        pairs: marker index pairs that share a colour.

    Returns:
        ``(camera, i, j)`` for each pair to swap in that camera.

    Raises:
        ValueError: on arrays of the wrong shape.
    """
    check_shape(points, (2, None, 2), "points")
    swaps = []
    current: FloatArray | None = None  # this frame's 3D, triangulated only when needed
    for i, j in pairs:
        (a0, b0), (a1, b1) = points[0, [i, j]], points[1, [i, j]]
        keep = epipolar_distance(f, np.stack([a0, b0]), np.stack([a1, b1]))
        cross = epipolar_distance(f, np.stack([b0, a0]), np.stack([a1, b1]))
        keep_ok, cross_ok = keep[np.isfinite(keep)], cross[np.isfinite(cross)]
        if cross_ok.size == 0 or cross_ok.max() > AGREE_PX:
            continue  # the crossed correspondences do not agree either: nothing to fix here
        if keep_ok.size and keep_ok.max() < SWAP_RATIO * AGREE_PX:
            continue  # nothing as tracked disagrees (points level with each other agree both ways)
        # Crossed: triangulate the crossed correspondences (b0, a1) and (a0, b1).
        image = np.stack([np.stack([b0, a0]), np.stack([a1, b1])])  # (2 cams, 2 points, 2)
        x, _, _ = triangulate(params, image)
        # Swapping camera 0 names (b0, a1) i and (a0, b1) j; swapping camera 1 the reverse.
        if current is None:
            current, _, _ = triangulate(params, points)
        cost_c0 = _chain_cost({i: x[0], j: x[1]}, current)
        cost_c1 = _chain_cost({i: x[1], j: x[0]}, current)
        if not np.isfinite(cost_c0) or not np.isfinite(cost_c1):  # no neighbours seen: where they were
            ref_i, ref_j = previous[i], previous[j]
            cost_c0 = max(np.linalg.norm(x[0] - ref_i), np.linalg.norm(x[1] - ref_j))
            cost_c1 = max(np.linalg.norm(x[1] - ref_i), np.linalg.norm(x[0] - ref_j))
            if not min(cost_c0, cost_c1) <= MAX_JUMP:
                continue  # neither labelling is where the markers were: not a swap
        swaps.append((0 if cost_c0 <= cost_c1 else 1, i, j))
    return swaps


#: A marker whose two views triangulate with a larger RMS reprojection error
#: (px) has one view on something else.
REJECT_PX = 12.0


def wrong_views(
    params: FloatArray,
    points: FloatArray,
    error: FloatArray,
    previous: FloatArray,
    reject_px: float = REJECT_PX,
) -> npt.NDArray[np.bool_]:
    """The views that disagree with the other camera and with where the marker was.

    A marker whose two image points do not meet in 3D (reprojection error
    above ``reject_px``) is followed somewhere else by one camera: a filter
    that jumped to a same-coloured marker whose twin was hidden, or onto a
    marker-coloured object. The wrong view is the one farther from the
    projection of the marker's last 3D position.

    Args:
        params : (2, 11) float, the two cameras' DLTs.
        points : (2, 6, 2) float, this frame's tracked points, nan = lost.
        error : (6,) float, their RMS reprojection errors (nan = not triangulated).
        previous : (6, 3) float, each marker's last 3D position (nan = unknown).
        reject_px: the error above which the views disagree.

    Returns:
        (2, 6) bool, the views to drop.

    Raises:
        ValueError: on arrays of the wrong shape.
    """
    check_shape(points, (2, None, 2), "points")
    check_shape(previous, (points.shape[1], 3), "previous")
    wrong = np.zeros(points.shape[:2], bool)
    with np.errstate(invalid="ignore"):
        bad = np.flatnonzero((error > reject_px) & np.isfinite(previous).all(axis=1))
    if bad.size:
        expected = project_all(params, previous[bad])  # (2, b, 2)
        miss = np.linalg.norm(points[:, bad] - expected, axis=2)  # (2, b)
        wrong[np.argmax(miss, axis=0), bad] = True
    return wrong

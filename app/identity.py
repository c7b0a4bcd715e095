"""Same-coloured markers put back under their own names, using both cameras.

Two markers of one colour look alike to a camera, so its tracker can follow
the wrong one (the method paper's sec. 3.3 failure), in one camera or in
both at once. The body tells: a marker's two image points must meet in 3D,
and its segments to its neighbours keep their lengths (as measured, else
shoulder width 100, upper arm and forearm 75). A pair whose views agree and
whose segments fit is left alone; otherwise the four labellings of the pair
(as tracked, swapped in camera 0, in camera 1, in both) are costed by those
two tests, plus a little for moving far from where the markers were, and
the cheapest wins when it is clearly cheaper (:func:`find_swaps`).

The same structure checks every marker: a marker whose two views do not
meet in 3D has one view on something else, and the view that misfits the
body is dropped (:func:`wrong_views`); a marker both cameras lost is looked
for among all blobs of its colour, as the pair of blobs that meets in 3D at
its segment lengths from its neighbours (:func:`locate`).

Pure numpy; the pipeline applies the results to the tracker.
"""

from __future__ import annotations

import warnings
from typing import Sequence

import numpy as np
import numpy.typing as npt

from .calibration.triangulate import depth_all, project_all, triangulate
from .chains import NOMINAL, SEGMENTS, misfit, misfits, on_sphere, rays
from .markers import CHAINS
from .types import FloatArray, check_shape

#: Correspondences whose epipolar distance is below this agree, px.
AGREE_PX = 6.0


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


#: A marker whose two views triangulate with a larger RMS reprojection error
#: (px) has one view on something else.
REJECT_PX = 12.0
#: Body units of misfit that one body unit of distance from the last position weighs.
DRIFT_WEIGHT = 0.2
#: Of two views that disagree, one whose blob shows less than this fraction of its
#: T-pose area, while the other shows more, is the wrong one: the sliver a limb in
#: front leaves of a marker (:attr:`armcap.tracker.TrackState.shown`).
SLIVER = 0.35
#: A relabelling may move no marker farther than this (body units) from
#: where it was a few frames before (a hand at 4 m/s moves about 35 a frame).
MAX_STEP = 60.0
#: Per pixel of reprojection error, body units of labelling cost.
REPROJ_WEIGHT = 1.0
#: A relabelling is taken when it costs this much less (body units) ...
SWAP_MARGIN = 8.0
#: ... and at most this fraction of the labels as tracked.
FIT_RATIO = 0.5
#: As tracked, a pair whose views agree and whose segments fit within this
#: (body units) is not examined further.
MISFIT = 12.0
#: A view this close (px) to the projection of its lost twin may be the twin's.
OCCLUDED_PX = 10.0
#: ... and is when the twin is nearer the camera by this fraction of the depth (about 7 body units).
DEPTH_MARGIN = 0.02
#: Two same-coloured markers whose last positions project within this (px) of one view are lined up
#: in that camera, the view the nearer one's (:func:`find_swaps`): about a band's diameter, the
#: last positions of a marker placed from one view being a few body units off.
LINED_UP_PX = 20.0
#: The four labellings of a pair: swapped in camera 0, in camera 1.
LABELLINGS = ((False, False), (True, False), (False, True), (True, True))


def _labelling_costs(params: FloatArray, points: FloatArray, pair: tuple[int, int], current: FloatArray,
                     previous: FloatArray, lengths: FloatArray) -> FloatArray:
    """The cost of each of :data:`LABELLINGS` of a same-coloured pair.

    Under a labelling, each marker of the pair is triangulated from its two
    views (or, with one view, placed on its ray at its chain neighbour's
    distance); its cost is the misfit of its segment lengths
    (:func:`armcap.chains.misfit`), plus :data:`REPROJ_WEIGHT` times its
    reprojection error, plus :data:`DRIFT_WEIGHT` times its distance from
    its last position. A labelling's cost is the mean over the pair; a
    relabelling that moves a marker more than :data:`MAX_STEP` from its last
    position costs infinity, except where both cameras see both markers and
    the labels swap in both: the pair's points stay where they are.

    Returns:
        (4,) float, nan where a labelling leaves nothing to measure.
    """
    idx = np.array(pair)
    swapped = np.array(LABELLINGS)[:, :, None]  # (4, 2 cams, 1)
    source = np.where(swapped, idx[::-1], idx)  # (4, 2 cams, 2 markers): whose point each takes
    image = points[np.arange(2)[None, :, None], source].transpose(1, 0, 2, 3).reshape(2, 8, 2)
    x, err, views = triangulate(params, image)
    x, err, views = x.reshape(4, 2, 3), np.nan_to_num(err.reshape(4, 2)), views.reshape(4, 2)
    pos = np.repeat(current[None], 4, axis=0)  # (4, 6, 3): the markers under each labelling
    pos[:, idx] = x
    one = np.argwhere(views == 1)
    if len(one):  # one view: on its ray, at its first known neighbour's distance
        centres, dirs = rays(params, image)
        dirs = dirs.reshape(2, 4, 2, 3)
        for k, n in one:
            m = int(idx[n])
            anchors = [(s, b if a == m else a) for s, (a, b) in enumerate(SEGMENTS)
                       if m in (a, b) and np.isfinite(pos[k, b if a == m else a]).all()]
            if anchors:
                c = 0 if np.isfinite(image[0, 2 * k + n, 0]) else 1
                s, anchor = anchors[0]
                x[k, n] = on_sphere(centres[c], dirs[c, k, n], pos[k, anchor], float(lengths[s]), previous[m])
                err[k, n] = 0.0
    fit = np.full((4, 2), np.nan)
    drift = np.full((4, 2), np.nan)
    for n, m in enumerate(idx):
        total, count = np.zeros(4), np.zeros(4)
        for s, (a, b) in enumerate(SEGMENTS):
            if m in (a, b):
                other = pos[:, b if a == m else a]  # (4, 3)
                d = np.abs(np.linalg.norm(x[:, n] - other, axis=1) - lengths[s])
                known = np.isfinite(d)
                total += np.where(known, d, 0.0)
                count += known
        with np.errstate(invalid="ignore"):
            fit[:, n] = np.where(count > 0, total / count, np.nan)
        drift[:, n] = np.linalg.norm(x[:, n] - previous[m], axis=1)
    # As tracked and swapped in both cameras, with all four views seen, the pair's two
    # 3D points are the same, only their labels trade: how far the pair moved is the
    # same for both (the nearer assignment to the last positions), and which labels
    # are right is the body's to say. (Counted apart, a swap that has lasted past
    # ``previous`` looks like a jump back and is never undone.)
    trade = bool(np.isfinite(points[:, idx]).all())  # all four views seen: the same two points
    if trade:
        better = 3 if np.nansum(drift[3]) < np.nansum(drift[0]) else 0
        drift[0] = drift[3] = drift[better]
    valid = np.isfinite(x).all(axis=2) & ~(np.isnan(fit) & np.isnan(drift))
    terms = np.where(valid, np.nan_to_num(fit) + REPROJ_WEIGHT * err + DRIFT_WEIGHT * np.nan_to_num(drift), np.nan)
    with np.errstate(invalid="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # a labelling with nothing to measure: nan
        costs = np.nanmean(terms, axis=1)
        jump = (valid & (drift > MAX_STEP)).any(axis=1)  # no marker jumps that far in a frame
    jump[0] = False
    jump[3] &= not trade
    costs[jump] = np.inf
    return costs


def _hands_back(params: FloatArray, points: FloatArray, previous: FloatArray, pair: tuple[int, int],
                seen: npt.NDArray[np.bool_], labelling: tuple[bool, bool]) -> bool:
    """Whether a labelling hands a camera's one view of a same-coloured pair to the marker that
    camera lost, where both markers' last positions project onto the view (within :data:`LINED_UP_PX`)
    and the lost one's is behind the other's: lined up, a camera sees the nearer one
    (:func:`nearer_twins`)."""
    idx = list(pair)
    proj = project_all(params, previous[idx])  # (c, 2, 2)
    depth = depth_all(params, previous[idx])  # (c, 2)
    for c, swapped in enumerate(labelling):
        if swapped and seen[c].sum() == 1:
            g = int(np.argmax(seen[c]))  # the seen one would give its view to the other
            gaps = np.hypot(*(points[c, idx[g]] - proj[c]).T)  # (2,)
            if np.all(gaps < LINED_UP_PX) and depth[c, 1 - g] > depth[c, g] / (1.0 - DEPTH_MARGIN):  # nan: False
                return True
    return False


def find_swaps(
    params: FloatArray,
    f: FloatArray,
    points: FloatArray,
    previous: FloatArray,
    pairs: Sequence[tuple[int, int]],
    lengths: FloatArray = NOMINAL,
    current: FloatArray | None = None,
) -> list[tuple[int, int, int]]:
    """Which camera has which shared-colour pair swapped.

    A pair whose views agree (epipolar distance below :data:`AGREE_PX`)
    and whose segments fit (:data:`MISFIT`) is left alone. Otherwise each
    of the four labellings of the pair (as tracked, swapped in either
    camera, swapped in both) is costed by how well it fits the body
    (:func:`_labelling_costs`), and the cheapest is taken when it beats the
    labels as tracked by :data:`SWAP_MARGIN` and :data:`FIT_RATIO`. A
    labelling that hands a camera's one view of the pair to the marker that
    camera lost is taken only when the labels as tracked misfit by more than
    twice :data:`MISFIT`: the lost marker is placed from one view, and a
    shoulder seen as two slivers sits off in depth, so smaller gains say
    nothing. Nor is it taken where both markers' last positions project
    onto that view and the lost one's is behind the other's
    (:func:`_hands_back`): lined up, the camera sees the nearer one, as
    :func:`nearer_twins` says, which handed the view back the next frame
    (crossing seed 15: the left elbow in front of the hidden right shoulder,
    its view handed over and back 13 times in 30 frames).

    Args:
        params : (2, 11) float, the two cameras' DLTs.
        f : (3, 3) float, their fundamental matrix (:func:`fundamental`).
        points : (2, 6, 2) float, this frame's tracked points, nan = lost.
        previous : (6, 3) float, each marker's last known body-frame position
            (nan = unknown).
        pairs: marker index pairs that share a colour.
        lengths : (5,) float, the segment lengths (:data:`armcap.chains.SEGMENTS`).
        current : (6, 3) float, ``points`` triangulated, if already done.

    Returns:
        ``(camera, i, j)`` for each pair to swap in that camera.

    Raises:
        ValueError: on arrays of the wrong shape.
    """
    check_shape(points, (2, None, 2), "points")
    swaps = []
    fits = None  # each marker's misfit as tracked
    for i, j in pairs:
        seen = np.isfinite(points[:, [i, j], 0])  # (2 cams, 2 markers)
        if not seen.any(axis=1).all():
            continue  # a camera that sees neither marker has nothing to swap
        keep = epipolar_distance(f, points[0, [i, j]], points[1, [i, j]])
        if seen.all() and keep.max() < AGREE_PX:
            if current is None:
                current, _, _ = triangulate(params, points)
            if fits is None:
                fits = misfits(current, lengths)
            if not fits[i] + fits[j] > 2 * MISFIT:
                continue
        if current is None:
            current, _, _ = triangulate(params, points)
        costs = _labelling_costs(params, points, (i, j), current, previous, lengths)
        if not np.isfinite(costs[0]) or not np.isfinite(costs[1:]).any():  # nothing to compare
            continue
        best = int(np.nanargmin(costs))
        handed = not seen[list(LABELLINGS[best])].all()  # a swapped camera sees one of the pair
        if handed and not costs[0] > 2 * MISFIT:
            continue
        if handed and _hands_back(params, points, previous, (i, j), seen, LABELLINGS[best]):
            continue
        if best and costs[best] < costs[0] - SWAP_MARGIN and costs[best] < FIT_RATIO * costs[0]:
            swaps += [(c, i, j) for c in range(2) if LABELLINGS[best][c]]
    return swaps




def nearer_twins(params: FloatArray, points: FloatArray, position: FloatArray,
                 pairs: Sequence[tuple[int, int]], radius: float = OCCLUDED_PX,
                 margin: float = DEPTH_MARGIN) -> list[tuple[int, int, int]]:
    """Views that belong to the nearer of two same-coloured markers.

    Where a same-coloured pair lines up in a camera (an arm crossing in front
    of the other shoulder), that camera sees one blob, the nearer marker's.
    A live view of marker ``a`` lying on the projection of its twin ``b``,
    which the camera has lost and which the other views put in front of
    ``a``, is ``b``'s: the filters are to be swapped, and ``a`` is hidden.

    Args:
        params : (c, 11) float, the cameras' DLTs.
        points : (c, 6, 2) float, this frame's points (undistorted), nan = lost.
        position : (6, 3) float, the markers' 3D positions (nan = unknown).
        pairs: marker index pairs that share a colour.
        radius: how near (px) the view must lie to the twin's projection.
        margin: how much nearer (fraction of the depth) the twin must be.

    Returns:
        ``(camera, a, b)`` for each view tracked as ``a`` that is ``b``'s.
    """
    check_shape(points, (len(params), None, 2), "points")
    check_shape(position, (points.shape[1], 3), "position")
    live = np.isfinite(points).all(axis=2).tolist()  # (c, 6)
    known = np.isfinite(position).all(axis=1).tolist()  # (6,): its projections are finite
    views = [(c, a, b) for i, j in pairs for a, b in ((i, j), (j, i)) for c in range(len(params))
             if live[c][a] and known[b] and not live[c][b]]  # a seen where its twin, placed, is lost
    if not views:
        return []
    proj = project_all(params, position)  # (c, 6, 2)
    depth = depth_all(params, position).T  # (6, c)
    return [(c, a, b) for c, a, b in views
            if np.hypot(*(points[c, a] - proj[c, b])) < radius and depth[b, c] < (1.0 - margin) * depth[a, c]]


def wrong_views(
    params: FloatArray,
    points: FloatArray,
    error: FloatArray,
    previous: FloatArray,
    lengths: FloatArray,
    reject_px: float = REJECT_PX,
    broken: npt.NDArray[np.bool_] | None = None,
    shown: FloatArray | None = None,
) -> npt.NDArray[np.bool_]:
    """The views that disagree with the other camera, and with the body.

    A marker whose two image points do not meet in 3D (reprojection error
    above ``reject_px``) is followed somewhere else by one camera: a filter
    that jumped to a same-coloured marker whose twin was hidden, or onto a
    marker-coloured object. Each view alone puts the marker on its ray at
    its chain neighbour's distance (:func:`armcap.chains.on_sphere`); the
    wrong view is the one whose point misfits the body more (the segment
    lengths to the neighbours seen, plus :data:`DRIFT_WEIGHT` times its
    distance from the marker's last position). Without a neighbour seen,
    it is the view farther from the projection of the last position. But
    a view that shows only a sliver of its marker (:data:`SLIVER`) while
    the other shows it is the wrong one, and it alone: a limb in front has
    left that camera the edge of the marker, off its centre. Such a view
    goes once it is :data:`AGREE_PX` off, not ``reject_px``: a hidden
    marker's filter on a piece of its twin's band, cut in two by a limb in
    front, meets the other view that well where the two markers lie along
    one epipolar line. A view whose share is 0 was not measured (the
    tracker gives that to two same-coloured bands it told apart by colour
    alone): it is no sliver. In crossing seed 2, the shoulder band beside
    its twin's, 8 px from its centre, was dropped every other frame as one.

    Args:
        params : (2, 11) float, the two cameras' DLTs.
        points : (2, 6, 2) float, this frame's tracked points, nan = lost.
        error : (6,) float, their RMS reprojection errors (nan = not triangulated).
        previous : (6, 3) float, each marker's last 3D position (nan = unknown).
        lengths : (5,) float, the segment lengths (:data:`armcap.chains.SEGMENTS`).
        reject_px: the error above which the views disagree.
        broken : (6,) bool, markers whose views meet but whose 3D position
            breaks the body (:func:`armcap.chains.implausible`): the worse
            view goes too, and the other with it when it alone misfits by
            more than :data:`MISFIT` (both views on something else).
        shown : (2, 6) float, how much of its marker each view shows
            (:attr:`armcap.tracker.TrackState.shown`, nan or 0 = unknown), or None.

    Returns:
        (2, 6) bool, the views to drop.

    Raises:
        ValueError: on arrays of the wrong shape.
    """
    check_shape(points, (2, None, 2), "points")
    check_shape(previous, (points.shape[1], 3), "previous")
    wrong = np.zeros(points.shape[:2], bool)
    sliver = np.zeros_like(wrong)
    if shown is not None:
        check_shape(shown, points.shape[:2], "shown")
        with np.errstate(invalid="ignore"):
            sliver = (shown > 0) & (shown < SLIVER) & (shown[::-1] >= SLIVER)  # (2, 6): nan compares False
    with np.errstate(invalid="ignore"):
        off = (error > reject_px) | (sliver.any(axis=0) & (error > AGREE_PX))
    if broken is not None:
        off |= broken & np.isfinite(points).all(axis=2).all(axis=0)
    bad = np.flatnonzero(off)
    if not bad.size:
        return wrong
    one = sliver[:, bad].any(axis=0)
    wrong[:, bad[one]] = sliver[:, bad[one]]  # the sliver goes, and it alone
    bad = bad[~one]
    current, _, _ = triangulate(params, points)
    current[bad] = np.nan
    centres, dirs = rays(params, points)
    for m in bad:
        anchors = [(s, b if a == m else a) for s, (a, b) in enumerate(SEGMENTS)
                   if m in (a, b) and np.isfinite(current[b if a == m else a]).all()]
        prev = previous[m]
        if anchors:
            s, anchor = anchors[0]
            cost = []
            for c in range(2):
                x = on_sphere(centres[c], dirs[c, m], current[anchor], float(lengths[s]), prev)
                drift = np.linalg.norm(x - prev) if np.isfinite(prev).all() else 0.0
                cost.append(float(misfit(m, x[None], current, lengths)[0]) + DRIFT_WEIGHT * drift)
            wrong[int(np.argmax(cost)), m] = True
            if broken is not None and broken[m] and min(cost) > MISFIT:
                wrong[:, m] = True
        elif np.isfinite(prev).all():
            miss = np.linalg.norm(points[:, m] - project_all(params, prev[None])[:, 0], axis=1)
            wrong[int(np.argmax(miss)), m] = True
    return wrong


def placed_on_slivers(placed: npt.ArrayLike, points: FloatArray, shown: FloatArray) -> npt.NDArray[np.bool_]:
    """The markers placed from one view (:func:`armcap.chains.place_single_view`) that is a sliver.

    A view that shows less than :data:`SLIVER` of its marker (a limb in front)
    is off the marker's centre by several pixels, and a position on its ray
    at a neighbour's distance is off by tens of body units. Such a position
    still tells the tracker where to look, but it is not worth reporting.

    Args:
        placed : (6,) bool, the markers placed from one view.
        points : (c, 6, 2) float, this frame's points, nan = lost.
        shown : (c, 6) float, how much of its marker each view shows (nan = unknown).

    Returns:
        (6,) bool.

    Raises:
        ValueError: on arrays of the wrong shape.
    """
    placed = np.asarray(placed, dtype=bool)
    check_shape(points, (None, len(placed), 2), "points")
    check_shape(shown, points.shape[:2], "shown")
    with np.errstate(invalid="ignore"):
        sliver = np.isfinite(points[..., 0]) & (shown < SLIVER)  # nan compares False
    return placed & sliver.any(axis=0)


#: A shoulder is put at least this fraction of the depth behind a same-coloured marker of the other arm.
SHOULDER_BEHIND = 0.05


def shoulders_behind(depth: FloatArray, pairs: Sequence[tuple[int, int]]) -> FloatArray:
    """Each camera's marker depths, with a shoulder behind the same-coloured marker of the other arm.

    A shoulder band sits on the torso, and the other arm's elbow or hand can
    only line up with it in a camera by reaching across in front of it.
    Their triangulated depths can say otherwise: the blob the two share pulls
    both estimates, and with them both depths, toward each other.

    Args:
        depth : (c, 6) float, each marker's depth in each camera (nan = unknown).
        pairs: marker index pairs that share a colour.

    Returns:
        (c, 6) float, a copy in which each such shoulder is at least
        :data:`SHOULDER_BEHIND` farther than its twin.
    """
    out = np.array(depth, dtype=np.float64)
    check_shape(out, (None, 6), "depth")
    for i, j in pairs:
        for s, o in ((i, j), (j, i)):
            arm = [n for n, chain in enumerate(CHAINS) if chain[0] == s]  # s a shoulder: its arm
            if arm and o in CHAINS[1 - arm[0]]:
                out[:, s] = np.fmax(out[:, s], out[:, o] * (1.0 + SHOULDER_BEHIND))  # nan twin: as it was
    return out


#: Two same-coloured markers triangulated closer than this (body units, about 8 cm)
#: are one: an elbow band and a shoulder band touching are farther apart.
CROWDED = 20.0


def crowded_twins(position: FloatArray, pairs: Sequence[tuple[int, int]], lengths: FloatArray,
                  shown: FloatArray | None = None, gap: float = CROWDED) -> npt.NDArray[np.bool_]:
    """The markers that sit on their same-coloured twin in 3D: their filters followed the twin.

    Two bands cannot be closer than their own thickness, so two markers of
    one colour triangulated within ``gap`` of each other are one marker,
    followed by both markers' filters in both cameras (an elbow that passed
    in front of its twin shoulder, whose filters stayed on the shoulder when
    the elbow moved on). Their views agree, so the other checks do not see
    it. The impostor is the one whose segments fit its chain worse
    (:func:`armcap.chains.misfit`). A pair one of whose views shows only a
    sliver of its marker (:data:`SLIVER`) is one band in front of the other,
    not one followed twice, and is left alone.

    Args:
        position : (6, 3) float, triangulated markers, nan = unknown.
        pairs: marker index pairs that share a colour.
        lengths : (5,) float, the segment lengths (:data:`armcap.chains.SEGMENTS`).
        shown : (c, 6) float, how much of its marker each view shows, or None.
        gap: body units.

    Returns:
        (6,) bool, the impostors.
    """
    x = np.asarray(position, dtype=np.float64)
    check_shape(x, (6, 3), "position")
    out = np.zeros(6, bool)
    for a, b in pairs:
        if not np.linalg.norm(x[a] - x[b]) < gap:  # nan -> False
            continue
        if shown is not None and np.any(np.asarray(shown)[:, [a, b]] < SLIVER):
            continue
        fit = [float(misfit(m, x[m][None], x, lengths)[0]) for m in (a, b)]
        if np.isfinite(fit).all():
            out[(a, b)[int(np.argmax(fit))]] = True
    return out


#: Two blobs whose triangulation reprojects worse than this (px) are not one marker.
LOCATE_PX = 8.0
#: A located marker's segments miss their lengths by at most this on average (body units).
LOCATE_TOLERANCE = 12.0
#: A candidate this close (body units) to a marker of its colour is that marker.
TWIN_GAP = 15.0


def locate(
    params: FloatArray,
    blobs: Sequence[FloatArray],
    marker: int,
    position: FloatArray,
    lengths: FloatArray,
    twins: Sequence[int] = (),
) -> tuple[FloatArray, tuple[int, int]] | None:
    """Find a marker both cameras lost among the blobs of its colour.

    Every pair of blobs, one per camera, is triangulated; a pair is the
    marker when its views meet (:data:`LOCATE_PX`), it sits at the segment
    lengths from the marker's neighbours (:data:`LOCATE_TOLERANCE`), and it
    is not a same-coloured marker already known (:data:`TWIN_GAP`). The
    best fitting pair wins.

    Args:
        params : (2, 11) float, the two cameras' DLTs.
        blobs: per camera, (k_c, 2) float blob centres (pinhole pixels).
        marker: the marker's index.
        position : (6, 3) float, this frame's markers (nan = unknown).
        lengths : (5,) float, the segment lengths.
        twins: the markers sharing ``marker``'s colour.

    Returns:
        the marker's (3,) position and the pair's blob indices, or None
        when no pair fits (or no neighbour is known).
    """
    b0, b1 = (np.asarray(b, dtype=np.float64).reshape(-1, 2) for b in blobs)
    if not len(b0) or not len(b1):
        return None
    i0, i1 = (a.ravel() for a in np.meshgrid(np.arange(len(b0)), np.arange(len(b1)), indexing="ij"))
    x, err, _ = triangulate(params, np.stack([b0[i0], b1[i1]]))
    with np.errstate(invalid="ignore"):
        ok = (err < LOCATE_PX) & (misfit(marker, x, position, lengths) < LOCATE_TOLERANCE)
        for t in twins:
            if np.isfinite(position[t]).all():
                ok &= np.linalg.norm(x - position[t], axis=1) > TWIN_GAP
    if not ok.any():
        return None
    cost = np.where(ok, misfit(marker, x, position, lengths), np.inf)
    best = int(np.argmin(cost))
    return x[best], (int(i0[best]), int(i1[best]))

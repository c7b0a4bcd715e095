"""The arm chains' constant lengths: measured as the session goes, used to
place a marker that only one camera sees and to catch one that breaks the body.

A marker seen by one camera lies on that camera's ray through its image
point. Its chain neighbour (the shoulder for an elbow, the elbow for a hand,
the other shoulder for a shoulder) is at a fixed distance, so the marker is
where the ray meets the sphere of that radius round the neighbour: of the
two crossings the one nearer to where the marker was (a marker whose
earlier position is not known is not placed). A ray that misses the
sphere (tracking noise, or a wrong length) gives the ray's point nearest to
it. This keeps an arm moving while one camera is blocked, instead of
freezing it.

Lengths start at the interface page's nominal ones (shoulder width 100,
upper arm and forearm 75) and follow the median of the well triangulated
measurements, since nobody has exactly the nominal proportions.

Pure numpy.
"""

from __future__ import annotations

from collections import deque

import numpy as np
import numpy.typing as npt

from .calibration.triangulate import projection_matrices
from .markers import CHAINS
from .types import FloatArray, check_shape

#: (marker, neighbour) of each segment, shoulders first, then each arm outward.
SEGMENTS: tuple[tuple[int, int], ...] = ((CHAINS[0][0], CHAINS[1][0]),) + tuple(
    seg for shoulder, elbow, hand in CHAINS for seg in ((shoulder, elbow), (elbow, hand)))
#: Nominal length of each segment (interface page), body units.
NOMINAL: FloatArray = np.array([100.0, 75.0, 75.0, 75.0, 75.0])
NOMINAL.setflags(write=False)
#: Measurements kept per segment for the median.
HISTORY = 300
#: Reprojection error (px) below which a triangulated segment is measured.
MEASURE_PX = 3.0
#: The medians are taken anew after this many measurements.
REFRESH = 50
#: A measurement more than this fraction off the current length is not taken.
MEASURE_TOLERANCE = 0.25
#: A segment more than this fraction off its length is broken (:func:`implausible`).
BROKEN = 0.5


class SegmentLengths:
    """Each segment's length: the median of recent good measurements.

    Args:
        history: measurements kept per segment.
    """

    def __init__(self, history: int = HISTORY) -> None:
        self._seen: list[deque[float]] = [deque(maxlen=history) for _ in SEGMENTS]
        self._a, self._b = (np.array(ends) for ends in zip(*SEGMENTS))
        self._lengths = NOMINAL.copy()
        self._since = 0  # measurements since the medians were taken

    @property
    def lengths(self) -> FloatArray:
        """``(5,) float`` current lengths, :data:`SEGMENTS` order."""
        if self._since >= REFRESH:
            self._lengths = np.array([np.median(s) if len(s) >= 10 else n for s, n in zip(self._seen, NOMINAL)])
            self._since = 0
        return self._lengths

    def update(self, position: npt.ArrayLike, error: npt.ArrayLike) -> None:
        """Take the segments of frames whose both ends triangulated well.

        Args:
            position : (n, 6, 3) float, triangulated markers (or the joints
                fitted to them, :func:`armcap.fit.fit_chains`), nan = missing.
            error : (n, 6) float, the markers' reprojection errors, px.
        """
        x, e = np.asarray(position, dtype=np.float64), np.asarray(error, dtype=np.float64)
        check_shape(x, (None, 6, 3), "position")
        check_shape(e, (x.shape[0], 6), "error")
        d = np.linalg.norm(x[:, self._a] - x[:, self._b], axis=2)  # (n, 5)
        with np.errstate(invalid="ignore"):
            ok = (e[:, self._a] < MEASURE_PX) & (e[:, self._b] < MEASURE_PX) & (
                np.abs(d / self.lengths - 1) < MEASURE_TOLERANCE)
        for s in np.flatnonzero(ok.any(axis=0)):
            self._seen[s].extend(d[ok[:, s], s].tolist())
        self._since += int(ok.sum())


def rays(params: npt.ArrayLike, image: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Each camera's centre and the unit rays through image points.

    Args:
        params : (c, 11) float, DLT parameters.
        image : (c, m, 2) float pixel points.

    Returns:
        centres : (c, 3) float.
        directions : (c, m, 3) float unit vectors (nan where the point is nan).
    """
    pm = projection_matrices(params)
    m, p4 = pm[:, :, :3], pm[:, :, 3]
    minv = np.linalg.inv(m)
    centres = -np.einsum("cij,cj->ci", minv, p4)
    im = np.asarray(image, dtype=np.float64)
    h = np.concatenate([im, np.ones(im.shape[:-1] + (1,))], axis=-1)
    # P (C + t d) = t (x, y, 1): t is the point's eq. 6-7 denominator, positive
    # in front of the camera (p12 = 1 at the body origin, which it sees).
    d = np.einsum("cij,cmj->cmi", minv, h)
    return centres, d / np.linalg.norm(d, axis=-1, keepdims=True)


def on_sphere(origin: FloatArray, direction: FloatArray, centre: FloatArray, radius: float,
              near: FloatArray) -> FloatArray:
    """Where a ray meets a sphere: the crossing nearer to ``near``.

    Args:
        origin : (3,) float ray origin.
        direction : (3,) float unit ray direction.
        centre : (3,) float sphere centre.
        radius: sphere radius.
        near : (3,) float, the point choosing between the two crossings
            (nan: the one nearer the camera).

    Returns:
        (3,) float; the ray's point nearest the sphere where it misses.
    """
    oc = origin - centre
    b = float(direction @ oc)
    disc = b * b - (float(oc @ oc) - radius * radius)
    if disc <= 0.0:
        return origin - b * direction
    roots = -b + np.array([-1.0, 1.0]) * np.sqrt(disc)
    roots = roots[roots > 0.0]
    if roots.size == 0:
        return origin - b * direction
    points = origin + roots[:, None] * direction
    if np.all(np.isfinite(near)):
        return points[np.argmin(np.linalg.norm(points - near, axis=1))]
    return points[0]


def place_single_view(
    params: npt.ArrayLike,
    image: npt.ArrayLike,
    position: npt.ArrayLike,
    lengths: npt.ArrayLike,
    previous: npt.ArrayLike,
) -> tuple[FloatArray, npt.NDArray[np.bool_]]:
    """Place the markers of one frame that only one camera sees.

    Markers are placed outward along each chain (shoulders, elbows, hands),
    so a hand can hang on an elbow that was itself placed.

    Args:
        params : (c, 11) float, DLT parameters.
        image : (c, 6, 2) float, tracked points, nan = lost.
        position : (6, 3) float, triangulated markers, nan = not triangulated.
        lengths : (5,) float, :data:`SEGMENTS` lengths.
        previous : (6, 3) float, each marker's last position; it chooses
            between the ray's two crossings, and a marker without one
            (nan) is not placed.

    Returns:
        position : (6, 3) float, completed.
        placed : (6,) bool, the markers placed here.
    """
    im = np.asarray(image, dtype=np.float64)
    x = np.array(position, dtype=np.float64)
    prev = np.asarray(previous, dtype=np.float64)
    check_shape(im, (None, 6, 2), "image")
    check_shape(x, (6, 3), "position")
    check_shape(prev, (6, 3), "previous")
    seen = np.isfinite(im[..., 0])  # (c, 6)
    todo = ~np.isfinite(x[:, 0]) & (seen.sum(axis=0) == 1) & np.isfinite(prev).all(axis=1)
    placed = np.zeros(6, bool)
    if not todo.any():
        return x, placed
    centres, dirs = rays(params, im)
    for s, (anchor, m) in enumerate(SEGMENTS):
        for marker, other in ((m, anchor), (anchor, m)) if s == 0 else ((m, anchor),):
            if todo[marker] and not placed[marker] and np.isfinite(x[other]).all():
                c = int(np.flatnonzero(seen[:, marker])[0])
                x[marker] = on_sphere(centres[c], dirs[c, marker], x[other], float(lengths[s]), prev[marker])
                placed[marker] = True
    return x, placed


def misfit(marker: int, candidates: npt.ArrayLike, position: npt.ArrayLike, lengths: npt.ArrayLike) -> FloatArray:
    """How far candidate positions of a marker sit from its known neighbours' distances.

    Args:
        marker: the marker's index.
        candidates : (k, 3) float positions the marker might be at.
        position : (6, 3) float, the other markers (nan = unknown).
        lengths : (5,) float, :data:`SEGMENTS` lengths.

    Returns:
        (k,) float, the mean absolute length error (body units) of the
        marker's segments whose other end is known; nan where none is.
    """
    x = np.asarray(candidates, dtype=np.float64).reshape(-1, 3)
    pos = np.asarray(position, dtype=np.float64)
    total, count = np.zeros(len(x)), 0
    for s, (a, b) in enumerate(SEGMENTS):
        if marker in (a, b):
            other = pos[b if a == marker else a]
            if np.isfinite(other).all():
                total += np.abs(np.linalg.norm(x - other, axis=1) - float(lengths[s]))
                count += 1
    return total / count if count else np.full(len(x), np.nan)


def misfits(position: npt.ArrayLike, lengths: npt.ArrayLike) -> FloatArray:
    """Each marker's :func:`misfit` where it is: all six from one pass over the segments.

    Args:
        position : (6, 3) float, the markers (nan = unknown).
        lengths : (5,) float, :data:`SEGMENTS` lengths.

    Returns:
        (6,) float, nan where a marker or all its neighbours are unknown.
    """
    pos = np.asarray(position, dtype=np.float64)
    check_shape(pos, (6, 3), "position")
    ends = np.array(SEGMENTS)
    off = np.abs(np.linalg.norm(pos[ends[:, 0]] - pos[ends[:, 1]], axis=1) - np.asarray(lengths, dtype=np.float64))
    known = np.isfinite(pos).all(axis=1).tolist()
    total, count = [0.0] * 6, [0] * 6
    for (a, b), d in zip(SEGMENTS, off.tolist()):  # in order, as misfit() adds them
        for m, other in ((a, b), (b, a)):
            if known[other]:
                total[m] += d
                count[m] += 1
    return np.array([t / n if n else np.nan for t, n in zip(total, count)])


def implausible(position: npt.ArrayLike, lengths: npt.ArrayLike, tolerance: float = BROKEN) -> npt.NDArray[np.bool_]:
    """The markers whose 3D positions break the body: a filter on something else in both cameras.

    Both cameras can follow the same wrong thing (a marker-coloured object
    that a sudden change of light left ungreyed), whose views then meet in
    3D. The body still tells: a segment is broken when its length is more
    than ``tolerance`` off, and a marker with two known segments (an elbow,
    a shoulder) that are both broken is elsewhere. A hand has one segment,
    which cannot tell the hand's fault from its elbow's (an elbow hidden
    behind its glove): hands are left to the other checks.

    Args:
        position : (6, 3) float, the markers (nan = unknown).
        lengths : (5,) float, :data:`SEGMENTS` lengths.
        tolerance: the fraction of a length beyond which a segment is broken.

    Returns:
        (6,) bool.
    """
    x = np.asarray(position, dtype=np.float64)
    check_shape(x, (6, 3), "position")
    seg = np.asarray(SEGMENTS)
    length = np.asarray(lengths, dtype=np.float64)
    d = np.linalg.norm(x[seg[:, 0]] - x[seg[:, 1]], axis=1)
    known = np.isfinite(d)
    with np.errstate(invalid="ignore"):
        broken = known & (np.abs(d - length) > tolerance * length)
    ends = np.zeros((len(SEGMENTS), 6), bool)
    ends[np.arange(len(SEGMENTS)), seg[:, 0]] = ends[np.arange(len(SEGMENTS)), seg[:, 1]] = True
    n_known = (ends & known[:, None]).sum(axis=0)  # (6,) segments to known neighbours
    n_broken = (ends & broken[:, None]).sum(axis=0)
    return (n_known >= 2) & (n_broken == n_known)

"""Errors of a processed session against the simulator's ground truth.

Used by the end-to-end tests and the benchmarks; pure numpy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .markers import CHAINS, MARKERS
from .types import BoolArray, FloatArray, check_shape


def angle_between(a: FloatArray, b: FloatArray) -> FloatArray:
    """Angles in degrees between vectors ``a`` and ``b`` ``(..., 3)``; nan where either is nan or zero."""
    na = np.linalg.norm(a, axis=-1)
    nb = np.linalg.norm(b, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        cos = np.sum(a * b, axis=-1) / (na * nb)
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


def segments(points: FloatArray) -> FloatArray:
    """Arm segment vectors of markers ``(..., 6, 3)``: ``(..., 4, 3)``.

    Order: right upper arm, right forearm, left upper arm, left forearm.
    """
    out = []
    for shoulder, elbow, hand in CHAINS:
        out.append(points[..., elbow, :] - points[..., shoulder, :])
        out.append(points[..., hand, :] - points[..., elbow, :])
    return np.stack(out, axis=-2)


def elbow_angles(points: FloatArray) -> FloatArray:
    """Elbow angles in degrees of markers ``(..., 6, 3)``: ``(..., 2)``, right then left; 180 = straight.

    The angle between the vectors elbow->shoulder and elbow->hand (the method
    paper's section 6.2 check: 90 degrees for a right angle, 180 for a
    straight arm).
    """
    seg = segments(points)
    return np.stack([180.0 - angle_between(seg[..., 0, :], seg[..., 1, :]),
                     180.0 - angle_between(seg[..., 2, :], seg[..., 3, :])], axis=-1)


@dataclass
class TrackingErrors:
    """2D errors per camera and marker over the frames where the truth is visible."""

    errors: FloatArray  # (n, c, 6) px, inf where the estimate is missing, nan where not visible
    visible: BoolArray  # (n, c, 6)

    def within(self, px: float = 15.0) -> FloatArray:
        """Fraction of visible frames within ``px`` of the truth, ``(c, 6)``."""
        ok = (self.errors <= px) & self.visible
        return ok.sum(axis=0) / np.maximum(self.visible.sum(axis=0), 1)

    def worst_within(self, px: float = 15.0) -> tuple[float, str]:
        """The worst marker's fraction within ``px`` and its name (``"left:right_hand"``)."""
        frac = self.within(px)
        c, m = np.unravel_index(np.argmin(frac), frac.shape)
        return float(frac[c, m]), f"{('left', 'right')[c]}:{MARKERS[m]}"


def tracking_errors(image: FloatArray, truth_image: FloatArray, visible: BoolArray) -> TrackingErrors:
    """Compare tracked pixel positions with the truth.

    Args:
        image : (n, c, 6, 2) float, tracked positions, nan where lost.
        truth_image : (n, c, 6, 2) float.
        visible : (n, c, 6) bool.
    """
    check_shape(image, (None, None, len(MARKERS), 2), "image")
    err = np.linalg.norm(image - truth_image, axis=-1)
    err = np.where(np.isnan(err), np.inf, err)
    err = np.where(visible, err, np.nan)
    return TrackingErrors(errors=err, visible=np.asarray(visible, bool))


@dataclass
class PoseErrors:
    """3D arm errors per frame."""

    direction: FloatArray  # (n, 4) degrees: R upper, R fore, L upper, L fore
    elbow: FloatArray  # (n, 2) degrees: right, left

    def summary(self) -> dict[str, float]:
        """Median and 95th percentile of the direction errors, median elbow error (nan-aware)."""
        d = self.direction[np.isfinite(self.direction)]
        e = self.elbow[np.isfinite(self.elbow)]
        return {
            "direction_median": float(np.median(d)) if d.size else float("nan"),
            "direction_p95": float(np.percentile(d, 95)) if d.size else float("nan"),
            "elbow_median": float(np.median(e)) if e.size else float("nan"),
            "missing": float(1.0 - d.size / max(self.direction.size, 1)),
        }


def pose_errors(position: FloatArray, truth: FloatArray) -> PoseErrors:
    """Arm direction and elbow-angle errors of body-frame markers ``(n, 6, 3)`` against the truth."""
    check_shape(position, (None, len(MARKERS), 3), "position")
    return PoseErrors(
        direction=angle_between(segments(position), segments(truth)),
        elbow=np.abs(elbow_angles(position) - elbow_angles(truth)),
    )


# --- per-scenario tracking metrics (issue 3): identity swaps, re-acquisition, honest confidence ---

#: The distance (px) within which an estimate counts as on its marker.
ON_MARKER_PX = 15.0


def runs(mask: BoolArray) -> tuple[np.ndarray, np.ndarray]:
    """Runs of True in a 1-D bool array: ``(starts, lengths)``, each ``(k,) int``."""
    m = np.asarray(mask, bool).ravel()
    edges = np.diff(np.concatenate([[0], m.view(np.int8), [0]]))
    starts = np.flatnonzero(edges == 1)
    return starts, np.flatnonzero(edges == -1) - starts


def _check_tracks(image: FloatArray, truth_image: FloatArray, visible: BoolArray) -> None:
    check_shape(np.asarray(image), (None, None, len(MARKERS), 2), "image")
    check_shape(np.asarray(truth_image), image.shape, "truth_image")
    check_shape(np.asarray(visible), image.shape[:3], "visible")


@dataclass
class Swaps:
    """Identity swaps per frame and track (see :func:`identity_swaps`).

    Attributes:
        swapped : (n, c, 6) bool, the estimate sits on another marker.
        longest : (c, 6) int, the longest run of consecutive swapped frames of each track.
        long_runs: how many runs (all tracks) last more than ``limit`` frames.
        limit: the run length (frames) a swap may last.
    """

    swapped: BoolArray
    longest: np.ndarray
    long_runs: int
    limit: int


def identity_swaps(image: FloatArray, truth_image: FloatArray, visible: BoolArray, px: float = ON_MARKER_PX,
                   limit: int = 5, own_visible: bool = False) -> Swaps:
    """Frames where an estimate is nearer another marker's truth than its own.

    A frame of track (camera c, marker m) is swapped when the estimate
    exists, is more than ``px`` from m's truth, and is nearer the truth of
    some other marker that is visible in that frame and camera. Whether m
    itself is visible does not matter (a hidden marker's estimate parked on
    its twin is a swap) unless ``own_visible``: then only frames where m is
    visible count (hidden frames are :func:`hidden_reported`'s business, and
    break runs).

    Args:
        image : (n, c, 6, 2) float, tracked positions, nan where lost.
        truth_image : (n, c, 6, 2) float.
        visible : (n, c, 6) bool.
        px: the on-marker distance.
        limit: runs longer than this many frames are counted in ``long_runs``.
        own_visible: count only frames where the estimate's own marker is visible.

    Raises:
        ValueError: on mismatched shapes.
    """
    image, truth_image, visible = np.asarray(image, float), np.asarray(truth_image, float), np.asarray(visible, bool)
    _check_tracks(image, truth_image, visible)
    # d[n, c, est, truth]: distance from each estimate to each marker's truth
    d = np.linalg.norm(image[:, :, :, None, :] - truth_image[:, :, None, :, :], axis=-1)
    own = np.diagonal(d, axis1=2, axis2=3)  # (n, c, 6)
    other = np.where(visible[:, :, None, :] & ~np.eye(len(MARKERS), dtype=bool)[None, None], d, np.inf)
    swapped = np.isfinite(own) & (own > px) & (other.min(axis=-1) < own)
    if own_visible:
        swapped &= visible
    longest = np.zeros(swapped.shape[1:], int)
    long_runs = 0
    for c in range(swapped.shape[1]):
        for m in range(swapped.shape[2]):
            _, lengths = runs(swapped[:, c, m])
            if lengths.size:
                longest[c, m] = int(lengths.max())
                long_runs += int(np.count_nonzero(lengths > limit))
    return Swaps(swapped, longest, long_runs, limit)


@dataclass
class Reacquisition:
    """Each return of a hidden marker (see :func:`reacquisition`).

    Attributes:
        events : (k, 4) int rows of (camera, marker, first visible frame, frames until within ``px``).
        censored : (k,) bool, the marker was never back within ``px`` before it was hidden
            again or the session ended (frames = the length of that visible run).
    """

    events: np.ndarray
    censored: BoolArray

    @property
    def frames(self) -> np.ndarray:
        """Frames until re-acquired, (k,) int."""
        return self.events[:, 3]

    def worst(self) -> int:
        """The most frames any return took (0 without returns)."""
        return int(self.frames.max()) if len(self.frames) else 0

    def late(self, limit: int = 5) -> int:
        """How many returns took more than ``limit`` frames."""
        return int(np.count_nonzero(self.frames > limit))


def reacquisition(image: FloatArray, truth_image: FloatArray, visible: BoolArray, px: float = ON_MARKER_PX,
                  min_hidden: int = 3) -> Reacquisition:
    """How many frames each marker takes to be tracked again after it was hidden.

    For every run of at least ``min_hidden`` frames in which a track
    (camera, marker) is not visible, after a frame where it was, and
    followed by a visible frame r: the number of frames from r until the
    estimate is first within ``px`` of the truth (0 = at once). If it never
    is before the marker is hidden again or the session ends, the count is
    the length of that visible run and the event is censored.

    Args:
        image : (n, c, 6, 2) float, tracked positions, nan where lost.
        truth_image : (n, c, 6, 2) float.
        visible : (n, c, 6) bool.
        px: the on-marker distance.
        min_hidden: the shortest hiding that counts, frames.

    Raises:
        ValueError: on mismatched shapes.
    """
    image, truth_image, visible = np.asarray(image, float), np.asarray(truth_image, float), np.asarray(visible, bool)
    _check_tracks(image, truth_image, visible)
    ok = np.linalg.norm(image - truth_image, axis=-1) <= px  # nan -> False
    events, censored = [], []
    n = len(visible)
    for c in range(visible.shape[1]):
        for m in range(visible.shape[2]):
            starts, lengths = runs(~visible[:, c, m])
            for start, length in zip(starts, lengths):
                back = start + length
                if start == 0 or length < min_hidden or back >= n:
                    continue
                vis_starts, vis_lengths = runs(visible[back:, c, m])
                seen = int(vis_lengths[0])  # vis_starts[0] == 0: visible at ``back``
                hits = np.flatnonzero(ok[back:back + seen, c, m])
                events.append((c, m, back, int(hits[0]) if hits.size else seen))
                censored.append(not hits.size)
    return Reacquisition(np.array(events, int).reshape(-1, 4), np.array(censored, bool))


def hidden_reported(image: FloatArray, truth_image: FloatArray, visible: BoolArray,
                    px: float = ON_MARKER_PX) -> dict[str, float]:
    """How often the tracker reports a point for a marker that is hidden ("honest confidence").

    Args:
        image : (n, c, 6, 2) float, tracked positions, nan where lost.
        truth_image : (n, c, 6, 2) float.
        visible : (n, c, 6) bool.
        px: the on-marker distance.

    Returns:
        ``reported``: the fraction of hidden (track, frame)s with a point;
        ``wrong``: the fraction with a point more than ``px`` from the
        (unseen) truth; ``hidden``: how many hidden (track, frame)s there are.
        Fractions are nan without hidden frames.

    Raises:
        ValueError: on mismatched shapes.
    """
    image, truth_image, visible = np.asarray(image, float), np.asarray(truth_image, float), np.asarray(visible, bool)
    _check_tracks(image, truth_image, visible)
    hidden = ~visible
    count = int(hidden.sum())
    point = np.all(np.isfinite(image), axis=-1)
    err = np.linalg.norm(image - truth_image, axis=-1)
    wrong = point & ~(err <= px)
    if not count:
        return {"reported": float("nan"), "wrong": float("nan"), "hidden": 0}
    return {"reported": float((point & hidden).sum() / count), "wrong": float((wrong & hidden).sum() / count),
            "hidden": count}


def scenario_metrics(image: FloatArray, truth_image: FloatArray, visible: BoolArray,
                     position: FloatArray | None = None, truth_points: FloatArray | None = None,
                     px: float = ON_MARKER_PX, limit: int = 5) -> dict[str, float | int | str]:
    """Every per-scenario figure of issue 3 in one flat dict.

    Args:
        image : (n, c, 6, 2) float, tracked positions, nan where lost.
        truth_image : (n, c, 6, 2) float.
        visible : (n, c, 6) bool.
        position : (n, 6, 3) float, the solved body-frame markers (optional; the frames to score).
        truth_points : (n, 6, 3) float, their truth (with ``position``).
        px: the on-marker distance.
        limit: the longest acceptable swap and re-acquisition, frames.

    Returns:
        ``within_worst`` (fraction) and ``within_worst_track``, ``tracks_below_99`` (of the tracks ever visible),
        ``swap_longest``, ``swaps_long`` (runs > limit), the same over frames where the
        marker itself is visible (``swap_longest_seen``, ``swaps_long_seen``), ``reacquire_max``,
        ``reacquire_late`` (> limit), ``reacquire_events``, ``hidden_reported``,
        ``hidden_wrong``, and with positions ``direction_median``, ``direction_p95``,
        ``elbow_median``, ``missing``.
    """
    track = tracking_errors(image, truth_image, visible)
    within = track.within(px)
    worst, where = track.worst_within(px)
    swaps = identity_swaps(image, truth_image, visible, px, limit)
    seen = identity_swaps(image, truth_image, visible, px, limit, own_visible=True)
    back = reacquisition(image, truth_image, visible, px)
    hidden = hidden_reported(image, truth_image, visible, px)
    out: dict[str, float | int | str] = {
        "within_worst": worst, "within_worst_track": where,
        "tracks_below_99": int(np.count_nonzero((within < 0.99) & track.visible.any(axis=0))),
        "swap_longest": int(swaps.longest.max()), "swaps_long": swaps.long_runs,
        "swap_longest_seen": int(seen.longest.max()), "swaps_long_seen": seen.long_runs,
        "reacquire_max": back.worst(), "reacquire_late": back.late(limit), "reacquire_events": len(back.frames),
        "hidden_reported": hidden["reported"], "hidden_wrong": hidden["wrong"],
    }
    if position is not None:
        if truth_points is None:
            raise ValueError("truth_points must be given with position")
        out.update(pose_errors(np.asarray(position, float), np.asarray(truth_points, float)).summary())
    return out

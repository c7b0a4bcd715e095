"""Initial marker regions from a T-pose, and blob re-detection (sec. 3.1).

``detect_tpose`` follows sec. 3.1 of the method paper: the candidate pixels
of each marker colour (eq. 2 distance below a threshold) are counted per
column; runs of columns with many candidates are column bands; inside each
band the candidates are counted per row, and runs of rows are the regions.
The regions are then given to the six markers by colour and by the T-pose's
left-to-right image order (right_hand ... left_hand), which tells apart two
markers of one colour, preferring large regions on the line of the arms
(a marker-coloured object off it gives way to the band on it).

``find_blobs`` (used for recovery, sec. 3.3) takes the connected components
of one colour's candidate mask, optionally inside a region of interest and
on a subsampled image.

Coordinates are pixel coordinates with the origin at the top-left pixel's
corner (pixel (col, row) has its centre at (col + 0.5, row + 0.5)).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import cv2
import numpy as np
import numpy.typing as npt

from .colour import ColourModel
from .errors import ArmcapError
from .markers import MARKERS
from .types import FloatArray, Image

#: Default largest eq. 2 distance of a candidate pixel (sigma 30 units).
THRESHOLD = 50.0
#: Default smallest region / blob, in full-resolution pixels.
MIN_AREA = 30
#: A column (row) is a candidate when it holds at least this many candidates.
MIN_RUN_PIXELS = 2
#: Column (row) runs closer than this many pixels are joined.
MAX_GAP = 2
#: At most this many regions per colour take part in the assignment.
MAX_CANDIDATES = 8


class TrackingError(ArmcapError):
    """Markers could not be found (no T-pose, a marker not seen)."""


@dataclass(frozen=True)
class Region:
    """A candidate region of one colour.

    Attributes:
        centre: ``(2,) float`` centroid of its candidate pixels.
        area: number of candidate pixels.
        box: ``(x0, y0, x1, y1)`` int, pixel index bounds (x1, y1 exclusive).
    """

    centre: FloatArray
    area: int
    box: tuple[int, int, int, int]


def _runs(flags: npt.NDArray[np.bool_], max_gap: int = MAX_GAP) -> list[tuple[int, int]]:
    """Return ``[start, stop)`` runs of True, joining runs split by short gaps."""
    padded = np.concatenate(([False], flags, [False])).astype(np.int8)
    edges = np.flatnonzero(np.diff(padded))
    runs = list(zip(edges[::2].tolist(), edges[1::2].tolist()))
    joined: list[tuple[int, int]] = []
    for start, stop in runs:
        if joined and start - joined[-1][1] <= max_gap:
            joined[-1] = (joined[-1][0], stop)
        else:
            joined.append((start, stop))
    return joined


def scan_regions(mask: npt.NDArray[np.bool_], min_area: int = MIN_AREA) -> list[Region]:
    """Return the regions of a candidate mask by column then row scan (sec. 3.1).

    Args:
        mask: ``(h, w) bool`` candidate pixels of one colour.
        min_area: regions with fewer candidate pixels are dropped.

    Returns:
        Regions, left to right.
    """
    regions: list[Region] = []
    columns = mask.sum(axis=0) >= MIN_RUN_PIXELS
    for c0, c1 in _runs(columns):
        band = mask[:, c0:c1]
        for r0, r1 in _runs(band.sum(axis=1) >= MIN_RUN_PIXELS):
            rows, cols = np.nonzero(band[r0:r1])
            if rows.size < min_area:
                continue
            centre = np.array([c0 + cols.mean() + 0.5, r0 + rows.mean() + 0.5])
            regions.append(Region(centre, int(rows.size), (c0, r0, c1, r1)))
    regions.sort(key=lambda r: float(r.centre[0]))
    return regions


def _assign(candidates: list[list[Region]], allow_skip: bool,
            weights: list[list[float]] | None = None) -> list[int | None] | None:
    """Choose one region per marker, strictly left to right in marker order.

    Maximises (number of markers assigned, total weighted area). Without
    ``allow_skip`` every marker must get a region; returns None when that
    is impossible.

    Args:
        candidates: per marker, the regions of its colour.
        allow_skip: whether a marker may stay unassigned (None).
        weights: per marker, a weight for each region's area (default 1).
    """
    n = len(candidates)
    Result = tuple[tuple[int, float], tuple[int | None, ...]]

    @lru_cache(maxsize=None)
    def best(i: int, last_x: float) -> Result | None:
        if i == n:
            return (0, 0), ()
        options: list[Result] = []
        if allow_skip:
            rest = best(i + 1, last_x)
            if rest is not None:
                options.append((rest[0], (None,) + rest[1]))
        for j, reg in enumerate(candidates[i]):
            x = float(reg.centre[0])
            rest = best(i + 1, x) if x > last_x else None
            if rest is not None:
                (count, area), choice = rest
                gain = reg.area * (1.0 if weights is None else weights[i][j])
                options.append(((count + 1, area + gain), (j,) + choice))
        return max(options, key=lambda o: o[0]) if options else None

    result = best(0, -np.inf)
    return None if result is None else list(result[1])


#: Markers within this fraction of the arm span from a line count as on it ...
LINE_TOLERANCE = 0.05
#: ... and a region's area counts exp(-(d / (LINE_SCALE * span))^2) at a distance d from it.
LINE_SCALE = 0.06


def _off_line(p: FloatArray, point: FloatArray, direction: FloatArray) -> float:
    d = p - point
    return float(abs(d[0] * direction[1] - d[1] * direction[0]))


def _arm_line(centres: FloatArray) -> tuple[FloatArray, FloatArray, float] | None:
    """The line through most of a T-pose's six marker centres: (point, unit direction, scale)."""
    span = float(np.ptp(centres[:, 0]))
    if span <= 0:
        return None
    best: tuple[int, float, FloatArray, FloatArray] | None = None
    for a in range(len(centres)):
        for b in range(a + 1, len(centres)):
            direction = centres[b] - centres[a]
            norm = float(np.hypot(*direction))
            if norm < 0.25 * span:
                continue
            direction = direction / norm
            off = np.array([_off_line(c, centres[a], direction) for c in centres])
            inliers = int(np.count_nonzero(off < LINE_TOLERANCE * span))
            key = (inliers, -float(off[off < LINE_TOLERANCE * span].sum()))
            if best is None or key > best[:2]:
                best = (key[0], key[1], centres[a], direction)
    if best is None or best[0] < 4:
        return None
    return best[2], best[3], LINE_SCALE * span


def detect_tpose(
    image: Image,
    model: ColourModel,
    camera: int = 0,
    threshold: float = THRESHOLD,
    min_area: int = MIN_AREA,
    require: bool = True,
) -> FloatArray:
    """Find the six markers in a T-pose image (sec. 3.1).

    Args:
        image: ``(h, w, 3) uint8`` BGR.
        model: the colour model.
        camera: the camera index, for error messages.
        threshold: largest eq. 2 distance of a candidate pixel.
        min_area: smallest region in pixels.
        require: raise when a marker is not found; otherwise leave it nan.

    Returns:
        ``(6, 2) float``: each marker's region centre, nan where not found.

    Raises:
        TrackingError: when ``require`` and a marker is not found, naming it.
        ValueError: when the image is not ``(h, w, 3) uint8``.
    """
    by_group: dict[int, list[Region]] = {}
    for g in np.unique(model.group):
        marker = int(np.flatnonzero(model.group == g)[0])
        regions = scan_regions(model.mask(image, marker, threshold), min_area)
        biggest = sorted(regions, key=lambda r: -r.area)[:MAX_CANDIDATES]
        by_group[int(g)] = sorted(biggest, key=lambda r: float(r.centre[0]))
    candidates = [by_group[int(model.group[m])] for m in range(len(MARKERS))]
    choice = _assign(candidates, allow_skip=True)
    assert choice is not None  # skipping makes every input feasible
    if all(j is not None for j in choice):
        # In a T-pose the markers lie along the arms' line: a marker-coloured
        # object off that line (a cushion behind the performer) gives way to
        # the smaller band on it.
        line = _arm_line(np.array([candidates[m][j].centre for m, j in enumerate(choice)]))
        if line is not None:
            point, direction, tau = line
            weights = [[float(np.exp(-(_off_line(r.centre, point, direction) / tau) ** 2)) for r in regs]
                       for regs in candidates]
            choice = _assign(candidates, allow_skip=True, weights=weights) or choice
    missing = [m for m, j in enumerate(choice) if j is None]
    if require and missing:
        names = ", ".join(MARKERS[m] for m in missing)
        why = (
            f" ({'its' if len(missing) == 1 else 'their'} colour is seen but not in T-pose order)"
            if all(candidates[m] for m in missing) else ""
        )
        raise TrackingError(f"no T-pose found in camera {camera}: {names} not seen{why}")
    out = np.full((len(MARKERS), 2), np.nan)
    for m, j in enumerate(choice):
        if j is not None:
            out[m] = candidates[m][j].centre
    return out


def find_blobs(
    image: Image,
    model: ColourModel,
    marker: int,
    roi: tuple[int, int, int, int] | None = None,
    step: int = 1,
    threshold: float = THRESHOLD,
    min_area: int = MIN_AREA,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Find the blobs of a marker's colour (for recovery, sec. 3.3).

    Args:
        image: ``(h, w, 3) uint8`` BGR.
        model: the colour model.
        marker: the marker index (any marker of the colour).
        roi: ``(x0, y0, x1, y1)`` pixel bounds to search (clipped to the
            image), the whole image when None.
        step: subsample the image by this factor (2 = every other row and
            column) for speed.
        threshold: largest eq. 2 distance of a candidate pixel.
        min_area: smallest blob, in full-resolution pixels.

    Returns:
        centres : ``(k, 2) float`` blob centroids; areas : ``(k,) float``
        in full-resolution pixels; reach : ``(k,) float`` half the longer
        side of each blob's bounding box, px (a band seen end-on is a ring,
        wider than its area says); largest first.

    Raises:
        ValueError: when step is not a positive integer.
    """
    if step < 1:
        raise ValueError(f"step must be >= 1, got {step}")
    x0, y0, x1, y1 = clip_roi(roi, image.shape)
    if x1 <= x0 or y1 <= y0:
        return no_blobs()
    mask = model.mask(image[y0:y1:step, x0:x1:step], marker, threshold).astype(np.uint8)
    return mask_blobs(mask, (x0, y0), step, min_area)


def clip_roi(roi: tuple[int, int, int, int] | None, shape: tuple[int, ...]) -> tuple[int, int, int, int]:
    """``(x0, y0, x1, y1)`` clipped to an image of ``shape`` (the whole image when None)."""
    h, w = shape[:2]
    x0, y0, x1, y1 = (0, 0, w, h) if roi is None else roi
    return max(0, int(x0)), max(0, int(y0)), min(w, int(x1)), min(h, int(y1))


def no_blobs() -> tuple[FloatArray, FloatArray, FloatArray]:
    """What :func:`mask_blobs` returns for a mask with no blob."""
    return np.zeros((0, 2)), np.zeros(0), np.zeros(0)


def mask_blobs(mask: npt.NDArray[np.uint8], origin: tuple[int, int] = (0, 0), step: int = 1,
               min_area: float = MIN_AREA) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The blobs of a colour mask, as :func:`find_blobs` returns them.

    Args:
        mask : (h, w) uint8, nonzero on the colour; sample (0, 0) is image
            pixel ``origin``, and samples are ``step`` pixels apart.
        origin: ``(x, y)`` of the mask's first sample in the image.
        step: the sampling step, px.
        min_area: smallest blob, in full-resolution pixels.

    Returns:
        centres : ``(k, 2) float`` centroids; areas : ``(k,) float`` px;
        reach : ``(k,) float`` half the longer side of each blob's bounding
        box, px; largest first.
    """
    _, _, stats, cents = cv2.connectedComponentsWithStats(mask, connectivity=8)
    areas = stats[1:, cv2.CC_STAT_AREA].astype(float) * step * step
    keep = areas >= min_area
    centres = cents[1:][keep] * step + np.array([origin[0] + 0.5, origin[1] + 0.5])
    areas = areas[keep]
    reach = 0.5 * step * stats[1:, [cv2.CC_STAT_WIDTH, cv2.CC_STAT_HEIGHT]][keep].max(axis=1).astype(float)
    order = np.argsort(-areas, kind="stable")
    return centres[order], areas[order], reach[order]

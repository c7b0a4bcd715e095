"""Sub-blob accuracy: each particle-filter estimate moved to the centre of its marker's blob.

The weighted mean of eq. 5 is pulled toward the part of a marker that looks
most like the reference colour: the lit side of a glove or band. Measured on
the simulator's ``slow`` scenario, eq. 5 sat 4-9 px from the centroid of the
marker's own pixels, with a consistent pull toward the light. Shading
changes brightness but hardly hue or saturation, so here a pixel belongs to
the marker when its hue is near the marker's (round the circle), its
saturation at least a fraction of the marker's and its value not far below:
the whole blob, lit and shaded halves alike, the connected blob under eq.
5's estimate, found in a window round it.

Its centre is the centre of the smallest circle round it
(:func:`blob_centre`), not its centroid. A band is a ring round the arm, and
the limbs leaving it hide part of it: an upper arm reaching toward a camera
covers the band's middle and one side, and what is left is a crescent whose
centroid lies 5-8 px off the joint. The limbs are narrower than the band, so
the band's outline survives, and with it the circle round it. Specks and
lines one sample thin that touch the blob (noise, the edge of a cushion of
the band's colour, a grey room tinted toward the band's colour by the light)
would widen the circle: it is taken round the blob's pixels of 0.7 of the
marker's saturation or more, opened by a 2 x 2 square. Every pixel of the
window is used: the circle follows the blob's edge, which a coarser sampling
would move by a sample at a time. On the
simulator's marker ID buffer (every 10th frame of ``slow``, ``angle-check``,
``crossing`` and ``punch``, seed 0), the shoulder bands' centroids sat 2.8-8.3
px RMS from their joints and the circles' centres 0.6-3.9 px; the elbow
bands' 3.1-5.7 px and 1.0-1.5 px; the gloves' 1.0-2.6 px and 0.6-1.3 px. A
blob wider than one marker can be (the room's colour under a changed light
joined to it) gives its centroid instead.

All windows of every camera are cut, converted and tested in one go
(:func:`refine_views`); the blob under each estimate is flood-filled from
it, and its circle is taken round the ends of its rows (the corners of its
convex hull are among them), which gives the circle round all its pixels.
Against labelling all windows at once and circling every pixel, a call on
the `slow` scenario went from 0.71 to 0.44 ms (timed ad hoc over 400 calls
captured from `armcap process`); both cameras' windows in one call instead
of one call each, 1.52 to 1.10 ms a frame pair (302 frame pairs' calls).

A band seen end on is a ring round the arm, and where its shaded side
fades it falls apart into pieces, the arm between them: given each
marker's outline (:func:`refine_views`), the blob takes the other pieces of
its core that fit with it in that circle (at least a quarter its size
each, not the specks and thin lines of a blend of colours at an edge). On
the simulator's lighting scenario, the left elbow band under the dim light
sat 12-13 px off for 60 frames on one side of its ring (seed 1).

Two same-coloured bands that touch in the image make one blob, whose
centre is neither's: :meth:`BlobRefiner.shared` tells whether two estimates
are on one blob, :meth:`BlobRefiner.split` gives each its own side, and
:meth:`BlobRefiner.beside` finds what shows of one band behind the other.
"""

from __future__ import annotations

from typing import Sequence

import cv2
import numpy as np
import numpy.typing as npt

from .colour import HUE_PERIOD, ColourModel
from .detect import clip_roi, mask_blobs, no_blobs
from .types import FloatArray, Image, check_shape

#: Half-size of the window round an estimate, px (a close glove is about 50 px across).
WINDOW = 32
#: Hue tolerance, OpenCV units (0..180 round the circle).
HUE_TOLERANCE = 12.0
#: A pixel needs at least this fraction of the marker's saturation ...
MIN_SATURATION = 0.45
#: ... and of its value (shaded halves keep more than this).
MIN_VALUE = 0.3
#: Markers whose reference is less saturated than this have no usable hue: not refined.
MIN_REFERENCE_SATURATION = 60.0
#: The window is sampled every this many pixels (every pixel: a circle round a blob follows
#: its edge, which coarser samples move by a sample at a time).
STEP = 1
#: Windows looked in at most for an estimate beside its blob, which runs out of the first.
LOOKS = 3
#: A blob under an estimate of less than this share of its marker's outline's disc takes the
#: other pieces of its core that fit in that outline (:func:`refine_views`) ...
RING_SHOWN = 0.7
#: ... of at least this fraction of the blob's pixels each.
RING_PIECE = 0.25
#: A blob of fewer samples than this leaves the estimate as it is.
MIN_AREA = 4
#: A blob's circle is taken round its pixels of at least this fraction of the marker's saturation
#: (a grey room tinted by the light passes the blob's own threshold in specks, rarely this one) ...
CORE_SATURATION = 0.7
#: ... and of those, round what an opening by this square (samples) leaves of it (the
#: union of the squares that fit inside: eroded from one corner, dilated back from the other).
_CORE = np.ones((2, 2), np.uint8)
#: What a tile's blob under an estimate is flood-filled with (its mask is 0 or 255).
_FILLED = 128


def blob_centre(xs: npt.ArrayLike, ys: npt.ArrayLike, limit: float = np.inf) -> FloatArray:
    """Where a marker's blob is centred: the centre of the smallest circle round its pixels.

    Args:
        xs, ys : (n,) int, the blob's pixel columns and rows.
        limit: the widest circle (radius, same units) one marker can make;
            a wider blob has more than the marker in it, and its centroid
            is taken instead.

    Returns:
        (2,) float, x and y in the same pixel units.
    """
    pts = np.stack([np.asarray(xs), np.asarray(ys)], axis=1).astype(np.float32)
    (cx, cy), r = cv2.minEnclosingCircle(pts)
    if r > limit:
        return pts.mean(axis=0).astype(np.float64)
    return np.array([cx, cy])


def _boxes(lo_h: int, hi_h: int, lo_s: float, lo_v: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """HSV boxes (lower, upper) for hues ``lo_h..hi_h`` round the circle (two where it wraps)."""
    period = int(HUE_PERIOD)
    spans = [(max(lo_h, 0), min(hi_h, period - 1))]
    if lo_h < 0:
        spans.append((lo_h + period, period - 1))
    if hi_h >= period:
        spans.append((0, hi_h - period))
    return [(np.array([a, lo_s, lo_v], np.float64), np.array([b, 255, 255], np.float64)) for a, b in spans if a <= b]


class BlobRefiner:
    """Moves estimates to the centre of their marker's blob.

    Args:
        model: the colour model (its ``reference`` gives H, S, V per marker).
        window: half-size of the search window, px.
        step: the window is sampled every ``step`` pixels (:data:`STEP`).
    """

    def __init__(self, model: ColourModel, window: int = WINDOW, step: int = STEP) -> None:
        self.window, self.step = int(window), int(step)
        ref = model.reference
        #: Per marker, the HSV boxes (lower, upper) whose union is its blob's colours:
        #: two boxes where the hue range wraps round 0/180.
        self.ranges: list[list[tuple[np.ndarray, np.ndarray]]] = []
        #: Per marker, the boxes taken out of them: a hue nearer another marker colour's, with
        #: that colour's saturation and value (a red glove is 15 units from a pink band; a pink
        #: band's edge blended with skin is as near in hue, but paler than the glove).
        self.exclusions: list[list[tuple[np.ndarray, np.ndarray]]] = []
        lows = np.ceil(np.stack([MIN_SATURATION * ref[:, 1], MIN_VALUE * ref[:, 2]], axis=1))
        colours = np.unique(model.group, return_index=True)[1]  # one marker of each colour
        hued = colours[ref[colours, 1] >= MIN_REFERENCE_SATURATION]
        for m, h0 in enumerate(ref[:, 0]):
            self.ranges.append(_boxes(int(np.ceil(h0 - HUE_TOLERANCE)), int(np.floor(h0 + HUE_TOLERANCE)), *lows[m]))
            gaps = (ref[hued, 0] - h0 + HUE_PERIOD / 2) % HUE_PERIOD - HUE_PERIOD / 2  # signed, round the circle
            out = []
            for j, gap in zip(hued, gaps):
                if gap > 0 and gap < 2 * HUE_TOLERANCE:
                    out += _boxes(int(np.floor(h0 + gap / 2)) + 1, int(np.floor(h0 + HUE_TOLERANCE)), *lows[j])
                elif gap < 0 and gap > -2 * HUE_TOLERANCE:
                    out += _boxes(int(np.ceil(h0 - HUE_TOLERANCE)), int(np.ceil(h0 + gap / 2)) - 1, *lows[j])
            self.exclusions.append(out)
        self.usable = ref[:, 1] >= MIN_REFERENCE_SATURATION
        self.core_saturation = CORE_SATURATION * ref[:, 1]

    def _mask(self, hsv: Image, marker: int, out: Image | None = None) -> Image:
        """(h, w) uint8, 255 where an HSV image's pixel has ``marker``'s colour (:attr:`ranges`,
        less :attr:`exclusions`); into ``out`` (contiguous) if given."""
        (lo, hi), *more = self.ranges[marker]
        mask = cv2.inRange(hsv, lo, hi, dst=out)
        for lo, hi in more:
            cv2.bitwise_or(mask, cv2.inRange(hsv, lo, hi), dst=mask)
        for lo, hi in self.exclusions[marker]:
            cv2.subtract(mask, cv2.inRange(hsv, lo, hi), dst=mask)  # 0 or 255 each: mask & ~other
        return mask

    def refine(self, image: Image, centres: npt.ArrayLike, markers: npt.ArrayLike,
               radius: npt.ArrayLike | None = None) -> tuple[FloatArray, FloatArray]:
        """Refined centres of one camera's markers (:func:`refine_views` of one camera).

        Args:
            image: the ``(h, w, 3) uint8`` BGR frame.
            centres : (k, 2) float, estimates (corner-origin pixels); nan rows are skipped.
            markers : (k,) int, the marker of each estimate.
            radius : (k,) float, the widest circle (px) each marker can
                make (:func:`blob_centre`), or None for no limit.

        Returns:
            as :func:`refine_views`.

        Raises:
            ValueError: on arrays of the wrong shape.
        """
        markers = np.asarray(markers, dtype=np.intp)
        return refine_views([self], [image], centres, np.zeros(markers.shape, np.intp), markers, radius)

    def blobs(self, image: Image, roi: tuple[int, int, int, int], marker: int) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The blobs of a marker's colour in a region, by the refining colours (shading kept).

        Args:
            image: the ``(h, w, 3) uint8`` BGR frame.
            roi: ``(x0, y0, x1, y1)`` pixel bounds (clipped to the image).
            marker: the marker.

        Returns:
            as :func:`armcap.detect.mask_blobs`: the blobs of :data:`MIN_AREA`
            pixels or more, largest first (none for an unusable colour).
        """
        x0, y0, x1, y1 = clip_roi(roi, image.shape)
        if not self.usable[marker] or x1 <= x0 or y1 <= y0:
            return no_blobs()
        return mask_blobs(self._mask(cv2.cvtColor(image[y0:y1, x0:x1], cv2.COLOR_BGR2HSV), marker), (x0, y0),
                          min_area=MIN_AREA)

    def _anchored(self, image: Image, anchors: FloatArray,
                  marker: int) -> tuple[npt.NDArray[np.int32], list[int], tuple[int, int]] | None:
        """The blobs of ``marker``'s colour in a window round two anchors, and the one under each.

        Returns:
            the window's labels (every ``step``-th pixel), the label of each anchor's blob (the
            one under it, else the nearest sizeable one) and the window's origin; None when the
            colour is not usable or the window holds no sizeable blob.
        """
        if not (self.usable[marker] and np.isfinite(anchors).all()):
            return None
        h, w = image.shape[:2]
        step = self.step
        mid = anchors.mean(axis=0)
        half = self.window + int(np.ceil(np.abs(anchors[0] - anchors[1]).max() / 2))
        x0, y0 = int(max(mid[0] - half, 0)), int(max(mid[1] - half, 0))
        x1, y1 = int(min(mid[0] + half, w)), int(min(mid[1] + half, h))
        tile = image[y0:y1:step, x0:x1:step]
        if tile.size == 0:
            return None
        mask = self._mask(cv2.cvtColor(tile, cv2.COLOR_BGR2HSV), marker)
        n, labels, stats, cents = cv2.connectedComponentsWithStats(mask, connectivity=8)
        big = np.flatnonzero(stats[1:, cv2.CC_STAT_AREA] >= MIN_AREA) + 1
        if n < 2 or big.size == 0:
            return None
        own = []
        for x, y in (anchors - (x0, y0) - 0.5) / step:  # anchors in tile pixels
            col, row = int(np.clip(x, 0, tile.shape[1] - 1)), int(np.clip(y, 0, tile.shape[0] - 1))
            label = labels[row, col]
            if label == 0 or stats[label, cv2.CC_STAT_AREA] < MIN_AREA:
                label = big[int(np.argmin(np.hypot(*(cents[big] - (x, y)).T)))]
            own.append(int(label))
        return labels, own, (x0, y0)

    def shared(self, image: Image, points: npt.ArrayLike, marker: int) -> bool:
        """Whether two points lie on one blob of ``marker``'s colour (each on the one under it, else
        the nearest sizeable one, as :meth:`split` takes them).

        Args:
            image: the ``(h, w, 3) uint8`` BGR frame.
            points : (2, 2) float, corner-origin pixels.
            marker: the marker whose colour is looked for.

        Raises:
            ValueError: on arrays of the wrong shape.
        """
        p = np.asarray(points, dtype=np.float64)
        check_shape(p, (2, 2), "points")
        found = self._anchored(image, p, marker)
        return found is not None and found[1][0] == found[1][1]

    def split(self, image: Image, anchors: npt.ArrayLike, marker: int,
              min_area: float = 0.0) -> tuple[FloatArray, FloatArray] | None:
        """The two sides of one blob that two same-coloured markers share.

        The blob's pixels go to the nearer anchor (where each marker's filter
        last was); each side's centroid is that marker's estimate (a side's
        cut edge is no band's outline, so not :func:`blob_centre`).

        Args:
            image: the ``(h, w, 3) uint8`` BGR frame.
            anchors : (2, 2) float, the two markers' last positions (corner-origin pixels).
            marker: the marker whose colour they share.
            min_area: the fewest pixels the blob has (one window round both
                anchors measures it, whichever side of each it lies).

        Returns:
            (2, 2) float centroids and (2,) float pixel counts, or None when the
            anchors do not lie on one blob of ``min_area`` pixels or more (or the
            colour is not usable).

        Raises:
            ValueError: on arrays of the wrong shape.
        """
        a = np.asarray(anchors, dtype=np.float64)
        check_shape(a, (2, 2), "anchors")
        found = self._anchored(image, a, marker)
        if found is None or found[1][0] != found[1][1]:
            return None
        labels, own, (x0, y0) = found
        step = self.step
        ys, xs = np.nonzero(labels == own[0])
        if len(xs) * step * step < min_area:
            return None
        pix = np.stack([xs, ys], axis=1).astype(np.float64)
        local = (a - (x0, y0) - 0.5) / step
        nearer = np.linalg.norm(pix - local[0], axis=1) <= np.linalg.norm(pix - local[1], axis=1)
        out, area = np.empty((2, 2)), np.empty(2)
        for i, side in enumerate((nearer, ~nearer)):
            if side.sum() < MIN_AREA:
                return None
            out[i] = pix[side].mean(axis=0) * step + 0.5 + (x0, y0)
            area[i] = side.sum() * step * step
        return out, area

    def beside(self, image: Image, front: npt.ArrayLike, radius: float, back: npt.ArrayLike,
               marker: int) -> tuple[FloatArray, float, FloatArray] | None:
        """What shows of a band behind a same-coloured one: the blob under it less the front band's disc.

        The blob pulls an estimate of the front band toward the one behind
        (two equal touching discs: to their midpoint). The front band's
        disc is centred on the smallest circle round its side of the blob
        (the pixels nearer ``front`` than ``back``): a band's outline, where
        more than half of it is on that side.

        Args:
            image: the ``(h, w, 3) uint8`` BGR frame.
            front : (2,) float, where the front band was (corner-origin pixels).
            radius: the front band's radius, px.
            back : (2,) float, the estimate of the band behind.
            marker: the marker whose colour they share.

        Returns:
            the (2,) float centroid and the pixel count of the blob's pixels
            outside the disc, and the (2,) float centre of the disc; None when
            fewer than :data:`MIN_AREA` pixels are outside, when ``back`` is
            within half the radius of ``front`` (that band is covered), or when
            the colour is not usable.

        Raises:
            ValueError: on arrays of the wrong shape.
        """
        f, b = np.asarray(front, dtype=np.float64), np.asarray(back, dtype=np.float64)
        check_shape(f, (2,), "front")
        check_shape(b, (2,), "back")
        if not np.hypot(*(b - f)) > radius / 2:  # covered (and too near for a side of its own)
            return None
        found = self._anchored(image, np.stack([f, b]), marker)
        if found is None:
            return None
        labels, own, (x0, y0) = found
        step = self.step
        ys, xs = np.nonzero(labels == own[1])
        x, y = xs * step + 0.5 + x0, ys * step + 0.5 + y0  # the pixels' centres
        if own[0] == own[1]:
            mine = np.hypot(x - f[0], y - f[1]) <= np.hypot(x - b[0], y - b[1])
            if mine.sum() >= MIN_AREA:
                (cx, cy), _ = cv2.minEnclosingCircle(np.stack([x[mine], y[mine]], axis=1).astype(np.float32))
                f = np.array([cx, cy], dtype=np.float64)
        outside = np.hypot(x - f[0], y - f[1]) > radius
        if outside.sum() < MIN_AREA:
            return None
        return np.array([x[outside].mean(), y[outside].mean()]), float(outside.sum() * step * step), f


def _pieces(others: npt.NDArray[np.bool_], own: npt.NDArray[np.bool_], least: float, radius: float) -> int:
    """Add to a tile's blob ``own`` (in place) the pieces of ``others`` (the rest of the tile's
    core, the pixels :func:`blob_centre` circles: no specks, no lines one sample thin) of ``least``
    pixels or more that fit with it in one circle of ``radius`` (tile pixels), nearest first; the
    pixels added."""
    n, labels, stats, cents = cv2.connectedComponentsWithStats(others.view(np.uint8), connectivity=8)
    big = np.flatnonzero(stats[1:, cv2.CC_STAT_AREA] >= least) + 1
    if big.size == 0:
        return 0
    ys, xs = np.nonzero(own)
    pts = np.stack([xs, ys], axis=1).astype(np.float32)
    (cx, cy), _ = cv2.minEnclosingCircle(pts)
    added = 0
    for label in big[np.argsort(np.hypot(cents[big, 0] - cx, cents[big, 1] - cy))].tolist():
        piece = labels == label
        py, px = np.nonzero(piece)
        both = np.concatenate([pts, np.stack([px, py], axis=1).astype(np.float32)])
        if cv2.minEnclosingCircle(both)[1] <= radius:
            own |= piece
            pts = both
            added += int(stats[label, cv2.CC_STAT_AREA])
    return added


def refine_views(refiners: Sequence[BlobRefiner], images: Sequence[Image], centres: npt.ArrayLike,
                 cameras: npt.ArrayLike, markers: npt.ArrayLike,
                 radius: npt.ArrayLike | None = None,
                 outline: npt.ArrayLike | None = None) -> tuple[FloatArray, FloatArray]:
    """Refined centres of estimates in several cameras, all windows at once.

    An estimate beside its blob (on none of its window's blobs), whose
    blob runs out of the window, is looked at again in a window round the
    blob's centre, up to :data:`LOOKS` windows in all: particles that
    slid off a band see only a sliver of it.

    Args:
        refiners: each camera's refiner (all of one window and step).
        images: each camera's ``(h, w, 3) uint8`` BGR frame.
        centres : (k, 2) float, estimates (corner-origin pixels); nan rows are skipped.
        cameras : (k,) int, the camera of each estimate.
        markers : (k,) int, the marker of each estimate.
        radius : (k,) float, the widest circle (px) each marker can
            make (:func:`blob_centre`), or None for no limit.
        outline : (k,) float, the radius (px) of each marker's outline, or
            None: other pieces of its colour that fit in one such circle with
            the blob under the estimate are the marker's too (a band seen
            end on, the arm through it, in two pieces where its shaded side
            has faded).

    Returns:
        refined : (k, 2) float, the blob's centre (:func:`blob_centre`), or the
            estimate where no blob was found.
        area : (k,) float, the blob's pixel count (0 where none).

    Raises:
        ValueError: on arrays of the wrong shape, or refiners of different windows.
    """
    centres = np.asarray(centres, dtype=np.float64)
    cameras = np.asarray(cameras, dtype=np.intp)
    markers = np.asarray(markers, dtype=np.intp)
    check_shape(centres, (None, 2), "centres")
    check_shape(cameras, (len(centres),), "cameras")
    check_shape(markers, (len(centres),), "markers")
    limit = np.full(len(centres), np.inf) if radius is None else np.asarray(radius, dtype=np.float64)
    check_shape(limit, (len(centres),), "radius")
    ring = np.full(len(centres), np.nan) if outline is None else np.asarray(outline, dtype=np.float64)
    check_shape(ring, (len(centres),), "outline")
    if len(refiners) != len(images):
        raise ValueError(f"need one image per refiner, got {len(images)} for {len(refiners)}")
    if len({(refiner.window, refiner.step) for refiner in refiners}) > 1:
        raise ValueError("the refiners' windows and steps differ")
    if cameras.size and not (0 <= cameras.min() and cameras.max() < len(refiners)):
        raise ValueError(f"cameras must be in 0..{len(refiners) - 1}")
    out, area, _, todo = _look(refiners, images, centres, cameras, markers, limit, ring)
    for _ in range(LOOKS - 1):
        if todo.size == 0:
            break
        out[todo], area[todo], cut, _ = _look(refiners, images, out[todo], cameras[todo], markers[todo], limit[todo],
                                              ring[todo])
        todo = todo[cut]
    return out, area


def _look(refiners: Sequence[BlobRefiner], images: Sequence[Image], centres: FloatArray,
          cameras: npt.NDArray[np.intp], markers: npt.NDArray[np.intp],
          limit: FloatArray, ring: FloatArray) -> tuple[FloatArray, FloatArray, npt.NDArray[np.intp], npt.NDArray[np.intp]]:
    """:func:`refine_views` in one window each; also the rows whose blob runs out of its window,
    and of those the ones whose estimate was beside the blob."""
    out = centres.copy()
    area = np.zeros(len(centres))
    usable = np.stack([refiner.usable for refiner in refiners])
    todo = np.flatnonzero(np.isfinite(centres).all(axis=1) & usable[cameras, markers])
    if todo.size == 0:
        return out, area, todo, todo
    cams = cameras[todo]
    h, w = np.array([img.shape[:2] for img in images])[cams].T  # each window's image size
    r, step = refiners[0].window, refiners[0].step
    full = 2 * r  # window side in image pixels, sampled every ``step``
    size = full // step
    # Window origins, clipped so every window lies inside the image.
    x0 = np.minimum(np.maximum(np.floor(centres[todo, 0]).astype(int) - r, 0), np.maximum(w - full, 0))
    y0 = np.minimum(np.maximum(np.floor(centres[todo, 1]).astype(int) - r, 0), np.maximum(h - full, 0))
    tiles = np.stack([images[c][y:y + full:step, x:x + full:step]
                      for c, x, y in zip(cams.tolist(), x0.tolist(), y0.tolist())])
    if tiles.shape[1:3] != (size, size):  # an image smaller than one window
        return out, area, todo[:0], todo[:0]
    hsv = cv2.cvtColor(tiles.reshape(-1, size, 3), cv2.COLOR_BGR2HSV).reshape(tiles.shape)
    m = markers[todo]
    # The tiles' masks stacked, each followed by an empty row, so one morphology pass
    # treats every tile apart.
    masks = np.zeros((len(todo), size + 1, size), np.uint8)
    for t, (c, mk) in enumerate(zip(cams.tolist(), m.tolist())):
        refiners[c]._mask(hsv[t], mk, out=masks[t, :size])
    # Each blob's core (what :func:`blob_centre` circles): its pixels of nearly the marker's
    # saturation, without lines and specks one sample thin (noise, the edge of clutter).
    core = masks.copy()
    core[:, :size] &= (hsv[..., 1] >= np.stack([refiner.core_saturation for refiner in refiners])[cams, m][:, None, None]).view(np.uint8)
    flat = core.reshape(-1, size)
    core = cv2.dilate(cv2.erode(flat, _CORE, anchor=(0, 0)), _CORE, anchor=(1, 1)).reshape(masks.shape)
    # Each tile's blob: the one under the estimate (filled from it), else the nearest
    # sizeable one (by centroid) in its tile.
    own = np.zeros(masks.shape, bool)
    beside = np.zeros(len(todo), bool)  # the estimate is on none of its tile's blobs
    local = (centres[todo] - np.stack([x0, y0], axis=1) - 0.5) / step  # estimates in tile pixels
    cells = np.minimum(np.maximum(local.astype(int), 0), size - 1).tolist()  # (col, row), as int() truncates
    pixel_area = step * step
    for t, (k, (col, row)) in enumerate(zip(todo.tolist(), cells)):
        tile = masks[t, :size]
        if tile[row, col]:
            pixels = cv2.floodFill(tile, None, (col, row), _FILLED, flags=8)[0]
            if pixels < MIN_AREA:
                continue
            np.equal(tile, _FILLED, out=own[t, :size])
        else:
            n, labels, stats, cents = cv2.connectedComponentsWithStats(tile, connectivity=8)
            big = np.flatnonzero(stats[1:, cv2.CC_STAT_AREA] >= MIN_AREA) + 1
            if big.size == 0:
                continue
            # A ring round the arm, the estimate on the arm inside it: the ring's box holds the
            # estimate, and its centroid may be farther than a piece of the ring cut off from it.
            x, y, bw, bh = stats[big, :4].T
            round_it = big[(x <= col) & (col < x + bw) & (y <= row) & (row < y + bh)]
            big = round_it if round_it.size else big
            label = big[int(np.argmin(np.hypot(*(cents[big] - local[t]).T)))]
            np.equal(labels, label, out=own[t, :size])
            pixels = int(stats[label, cv2.CC_STAT_AREA])
            beside[t] = True
        area[k] = pixels * pixel_area
    # A ring fallen apart in pieces: the others of its core that fit in the marker's outline are its
    # too. Counted for all tiles at once: most have too few other pixels for a piece.
    ringed = area[todo] < RING_SHOWN * np.pi * ring[todo] ** 2  # nan: False
    if ringed.any():
        others = (core[:, :size] > 0) & ~own[:, :size]
        least = np.maximum(MIN_AREA, RING_PIECE * area[todo] / pixel_area)
        enough = np.count_nonzero(others.reshape(len(todo), -1), axis=1) >= least
        for t in np.flatnonzero(ringed & enough & (area[todo] > 0)).tolist():
            k = todo[t]
            area[k] += _pieces(others[t], own[t, :size], least[t], ring[k] / step) * pixel_area
    circled = own & (core > 0)
    # The smallest circle round a set of pixels touches only its convex hull, whose corners
    # are each the leftmost or rightmost pixel of their row: circle those, two a row.
    tt, rr = np.nonzero(circled.any(axis=2))
    ends = np.stack([circled[tt, rr].argmax(axis=1), size - 1 - circled[tt, rr, ::-1].argmax(axis=1)], axis=1)
    rim = np.stack([ends, np.repeat(rr[:, None], 2, axis=1)], axis=2).reshape(-1, 2).astype(np.float32)
    bounds = (2 * np.searchsorted(tt, np.arange(len(todo) + 1))).tolist()
    origins = np.stack([x0, y0], axis=1).tolist()
    for t in np.flatnonzero(area[todo] > 0).tolist():
        k = todo[t]
        lo, hi = bounds[t], bounds[t + 1]
        if hi > lo:
            (cx, cy), spread = cv2.minEnclosingCircle(rim[lo:hi])
            if spread > limit[k] / step:  # wider than one marker: the core's centroid (blob_centre)
                ys, xs = np.nonzero(circled[t])
                cx, cy = xs.mean(), ys.mean()
        else:  # a core too thin for the opening: the whole blob
            ys, xs = np.nonzero(own[t])
            cx, cy = blob_centre(xs, ys, limit[k] / step)
        # A tile pixel i samples image pixel x0 + step * i, whose centre is at + 0.5.
        ox, oy = origins[t]
        out[k, 0], out[k, 1] = cx * step + 0.5 + ox, cy * step + 0.5 + oy
    # A blob that runs out of its window (where that is not the image's edge).
    cut = (own[:, 0].any(axis=1) & (y0 > 0)) | (own[:, size - 1].any(axis=1) & (y0 + full < h))
    cut |= (own[:, :size, 0].any(axis=1) & (x0 > 0)) | (own[:, :size, size - 1].any(axis=1) & (x0 + full < w))
    return out, area, todo[cut], todo[cut & beside]

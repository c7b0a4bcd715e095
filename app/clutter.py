"""Marker-coloured things in the room, kept from capturing a filter.

A red mug on the desk, a pink cushion, a green book: blobs of a marker's
colour that are no marker. Left in the image, a filter passing near one
drifts onto it (it is bigger and evenly lit) and stays. The cameras stand
still, so such things are found once, in the T-pose frames: every pixel of a
marker colour outside the six markers' own blobs. Later, a pixel of that
clutter that still looks as it did then (within :data:`STATIC_TOLERANCE`, in
this frame's light) is background, and is greyed out before tracking. A
marker passing in front of the clutter changes those pixels, so it is
still seen there; the clutter itself never is.

A changed light can give something else a marker's colour (a purple book
under a dim, cold light reads as pink as a band): when a camera's light has
moved far enough, its T-pose image in the new light is scanned again
(:meth:`StaticClutter.relight`).

Only the clutter's bounding boxes are touched, so a room without clutter
costs nothing.
"""

from __future__ import annotations

from typing import Sequence

import cv2
import numpy as np
import numpy.typing as npt

from .colour import ColourModel
from .types import FloatArray, Image

#: A clutter pixel within this (8-bit, every channel) of its T-pose value is background.
STATIC_TOLERANCE = 24
#: Eq. 2 distance of the pixels counted as marker-coloured.
DISTANCE = 60.0
#: Clutter masks are grown by this many pixels (edges blur and compress differently, and an edge
#: left over is a line of a marker's colour that would widen the circle of a band it touches).
GROW = 4
#: Clutter blobs smaller than this (pixels) are noise.
MIN_AREA = 12
#: A camera's room is scanned again once its light has moved this much (any channel's gain) ...
RESCAN_GAIN = 0.1
#: ... at every this many pixels (a quarter of the cost; the masks are grown by GROW anyway).
RESCAN_STEP = 2
#: What clutter pixels are replaced with: a grey no marker matches.
GREY = (128, 128, 128)
GREY_PIXEL = np.array(GREY, np.uint8)
_ZERO = (0, 0, 0)
_TOLERANCE = (STATIC_TOLERANCE,) * 3


class StaticClutter:
    """The clutter of each camera, found in the T-pose frames.

    Args:
        model: the colour model.
        images: one ``(h, w, 3) uint8`` BGR T-pose image per camera.
        found : (c, 6, 2) float, the markers found in them (nan = not found).

    Attributes:
        boxes: per camera, the ``(x0, y0, x1, y1)`` of each clutter blob.
    """

    def __init__(self, model: ColourModel, images: Sequence[Image], found: npt.ArrayLike) -> None:
        self._tpose = [np.asarray(img).copy() for img in images]
        self._spots = np.asarray(found, dtype=np.float64)
        self._found_at = [self._coloured(model, img) for img in self._tpose]  # in the T-pose light
        self._scanned_at = np.ones((len(self._tpose), 3))  # the gain each camera was last scanned at
        self._buffers: dict[int, Image] = {}
        self._lit: dict[int, tuple[tuple[float, ...], list[Image], list[Image]]] = {}  # camera: (gain, refs, lit refs)
        self.boxes: list[list[tuple[int, int, int, int]]] = [[] for _ in self._tpose]
        self._masks: list[list[npt.NDArray[np.uint8]]] = [[] for _ in self._tpose]  # 255 on the clutter
        self._reference: list[list[Image]] = [[] for _ in self._tpose]
        self._greys: list[list[Image]] = [[] for _ in self._tpose]  # GREY, the size of each box
        for c in range(len(self._tpose)):
            self._find(c, self._found_at[c])

    def relight(self, models: Sequence[ColourModel], gains: FloatArray) -> None:
        """Look again under each camera's new light: what the T-pose room looks like in it.

        A thing of no marker's colour in the T-pose light may take one in
        another (a purple book under a dim, cold light reads as pink as a
        band). A camera whose gain has moved over :data:`RESCAN_GAIN` since
        its last look has its T-pose image times the gain scanned with its lit
        colour model (every :data:`RESCAN_STEP`-th pixel); what is found joins
        what the T-pose light found.

        Args:
            models: each camera's lit colour model.
            gains : (c, 3) float, each camera's light against the T-pose.
        """
        for c, (model, img) in enumerate(zip(models, self._tpose)):
            g = np.asarray(gains[c], dtype=np.float64)
            if np.abs(g - self._scanned_at[c]).max() <= RESCAN_GAIN:
                continue
            self._scanned_at[c] = g
            lit = self._coloured(model, cv2.multiply(img, tuple(g) + (0.0,)), RESCAN_STEP)
            # Only what fills a 5 x 5 square: a dim light draws the colours together, and a
            # noisy room's specks pass (under gains of 0.55-0.65, 8% of a noisy grey's pixels).
            lit = cv2.morphologyEx(lit, cv2.MORPH_OPEN, np.ones((5, 5), np.uint8))
            self._find(c, self._found_at[c] | lit)

    @staticmethod
    def _coloured(model: ColourModel, image: Image, step: int = 1) -> npt.NDArray[np.uint8]:
        """(h, w) uint8, 255 where ``image`` has any marker's colour (:data:`DISTANCE`), judged
        at every ``step``-th pixel (each standing for its ``step`` x ``step`` square)."""
        h, w = image.shape[:2]
        sub = image[::step, ::step]
        coloured = np.zeros(sub.shape[:2], np.uint8)
        for g in np.unique(model.group):
            coloured |= model.mask(sub, int(np.flatnonzero(model.group == g)[0]), DISTANCE).astype(np.uint8) * 255
        return np.repeat(np.repeat(coloured, step, axis=0), step, axis=1)[:h, :w]

    def _find(self, camera: int, coloured: npt.NDArray[np.uint8]) -> None:
        """Camera ``camera``'s clutter: the marker-coloured blobs of its T-pose image but the markers'."""
        img, spots = self._tpose[camera], self._spots[camera]
        kernel = np.ones((2 * GROW + 1, 2 * GROW + 1), np.uint8)
        n, labels, stats, _ = cv2.connectedComponentsWithStats(coloured, connectivity=8)
        own = {int(labels[int(y), int(x)]) for x, y in spots[np.isfinite(spots).all(axis=1)]
               if 0 <= int(y) < img.shape[0] and 0 <= int(x) < img.shape[1]}
        boxes, masks, refs = [], [], []
        for label in range(1, n):
            if label in own or stats[label, cv2.CC_STAT_AREA] < MIN_AREA:
                continue
            x, y, w, h = stats[label, :4]
            x0, y0 = max(0, x - GROW), max(0, y - GROW)
            x1, y1 = min(img.shape[1], x + w + GROW), min(img.shape[0], y + h + GROW)
            blob = cv2.dilate((labels[y0:y1, x0:x1] == label).astype(np.uint8), kernel) * np.uint8(255)
            boxes.append((x0, y0, x1, y1))
            masks.append(blob)
            refs.append(img[y0:y1, x0:x1].copy())
        self.boxes[camera], self._masks[camera], self._reference[camera] = boxes, masks, refs
        self._greys[camera] = [np.full_like(ref, GREY_PIXEL) for ref in refs]

    def _lit_reference(self, camera: int, gains: FloatArray | None) -> list[Image]:
        """Camera ``camera``'s clutter as its T-pose image showed it, in the light of ``gains``
        (kept for the last gain: it changes only when the tracker lights its models anew)."""
        g = None if gains is None or np.all(gains[camera] == 1.0) else tuple(np.asarray(gains[camera], float).tolist())
        if g is None:
            return self._reference[camera]
        kept = self._lit.get(camera)
        if kept is None or kept[0] != g or kept[1] is not self._reference[camera]:
            kept = self._lit[camera] = (g, self._reference[camera],
                                        [cv2.multiply(ref, g + (0.0,)) for ref in self._reference[camera]])
        return kept[2]

    def remove(self, images: Sequence[Image], gains: FloatArray | None = None,
               in_place: bool = False) -> list[Image]:
        """Grey out the clutter that still looks as it did in the T-pose.

        Args:
            images: one ``(h, w, 3) uint8`` BGR image per camera.
            gains : (c, 3) float, each camera's light against the T-pose
                (:class:`armcap.lighting.LightingGain`), or None (1).
            in_place: grey the clutter in ``images`` themselves (frames the
                caller has no further use for: a whole-frame copy is most of
                the cost).

        Returns:
            the images; without ``in_place``, a camera's with clutter is a
            copy, kept and reused from call to call (valid until the next call).
        """
        out = []
        for c, img in enumerate(images):
            if not self.boxes[c]:
                out.append(img)
                continue
            if not in_place:
                buf = self._buffers.get(c)
                if buf is None or buf.shape != img.shape:
                    buf = self._buffers[c] = np.empty_like(img)
                np.copyto(buf, img)  # into a kept buffer: the caller's frame stays as it was
                img = buf
            for (x0, y0, x1, y1), mask, ref, grey in zip(self.boxes[c], self._masks[c], self._lit_reference(c, gains),
                                                         self._greys[c]):
                sub = img[y0:y1, x0:x1]
                still = cv2.inRange(cv2.absdiff(sub, ref), _ZERO, _TOLERANCE)  # every channel within
                cv2.copyTo(grey, cv2.bitwise_and(still, mask), sub)
            out.append(img)
        return out

"""Exposure and white-balance drift, measured on the still background and undone.

A webcam's auto exposure and auto white balance rescale every pixel's
channels as the light changes (a lamp switched on, a cloud, the performer
filling more of the view). To the colour model of eq. 2 that looks like the
markers changing colour, and a fixed reference loses them. The cameras
stand still, so the room behind the performer is a colour chart that is
always there: a sparse grid of its pixels is kept from the T-pose frames,
and each frame's per-channel gain is the median, over the grid, of the
current value divided by the kept one. The median ignores the grid points
the performer covers (fewer than half of them at a desk). The tracker lights
its colour model by the gain (:meth:`armcap.colour.ColourModel.lit`), so every
stage (particles, recovery, blob refinement) looks for the markers' colours
as this frame's light shows them.

A marker-coloured object cannot pull the model: it is one patch of the grid
at most, and the gain is the same for every marker.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import numpy.typing as npt

from .types import FloatArray, Image

#: Grid of background samples, columns x rows.
GRID = (20, 15)
#: Samples darker or brighter than these (8-bit) say little about a gain.
DARKEST, BRIGHTEST = 24, 235
#: Each measured gain is blended in with this weight (noise vs lag).
FOLLOW = 0.6
#: The model is lit anew when a gain moves this far from the one it was lit by.
TOLERANCE = 0.02
#: Fewer usable samples than this and the gain is kept.
MIN_SAMPLES = 40


def _median(rows: npt.NDArray[np.float32]) -> npt.NDArray[np.float32]:
    """``np.median(rows, axis=1)``, the same values, without its overhead (a fifth of the time on 300 samples)."""
    n = rows.shape[1]
    half = n // 2
    if n % 2:
        return np.partition(rows, half, axis=1)[:, half]
    return np.mean(np.partition(rows, (half - 1, half), axis=1)[:, half - 1:half + 1], axis=1)


class LightingGain:
    """Per-camera, per-channel gain of the light against the T-pose frames.

    Args:
        references: one ``(h, w, 3) uint8`` BGR image per camera (the T-pose).
        grid: background samples, columns x rows.

    Attributes:
        gain : (c, 3) float, the current BGR gains (1 = the T-pose light).
    """

    def __init__(self, references: Sequence[Image], grid: tuple[int, int] = GRID) -> None:
        self._samples: list[np.ndarray] = []  # flat pixel indices of the usable samples
        self._log_reference: list[FloatArray] = []
        for img in references:
            h, w = img.shape[:2]
            xs = ((np.arange(grid[0]) + 0.5) * w / grid[0]).astype(np.intp)
            ys = ((np.arange(grid[1]) + 0.5) * h / grid[1]).astype(np.intp)
            flat = (ys[:, None] * w + xs[None, :]).ravel()
            ref = np.take(img.reshape(-1, 3), flat, axis=0)
            usable = ((ref > DARKEST) & (ref < BRIGHTEST)).all(axis=1)
            self._samples.append(flat[usable])
            self._log_reference.append(np.log(ref[usable].astype(np.float32)))
        self.gain: FloatArray = np.ones((len(self._samples), 3))

    def measure(self, images: Sequence[Image]) -> FloatArray:
        """This frame's gain of each camera, blended into :attr:`gain`.

        Args:
            images: one ``(h, w, 3) uint8`` BGR image per camera.

        Returns:
            (c, 3) float, the updated :attr:`gain`.
        """
        for c, img in enumerate(images):
            now = np.take(img.reshape(-1, 3), self._samples[c], axis=0)
            ok = ((now > DARKEST // 2) & (now < 255)).all(axis=1)
            if np.count_nonzero(ok) < MIN_SAMPLES:
                continue
            ratio = np.log(now[ok].astype(np.float32)) - self._log_reference[c][ok]
            measured = np.exp(_median(ratio.T))
            self.gain[c] += FOLLOW * (measured - self.gain[c])
        return self.gain

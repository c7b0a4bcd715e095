"""Sub-blob accuracy: each particle-filter estimate moved to its marker blob's centroid.

The weighted mean of eq. 5 is pulled toward the part of a marker that looks
most like the reference colour: the lit side of a glove or band. Measured on
the simulator's ``slow`` scenario, eq. 5 sat 4-9 px from the centroid of the
marker's own pixels, with a consistent pull toward the light, while that
centroid lay within 1 px of a glove's centre. Shading changes brightness
but hardly hue or saturation, so here a pixel belongs to the marker when its
hue is near the marker's (round the circle), its saturation at least a
fraction of the marker's and its value not far below: the whole blob, lit
and shaded halves alike. The estimate then becomes the centroid of the
connected blob under it, found in a window round eq. 5's estimate.

All windows of a camera are cut, converted and tested in one go; only the
connected-component pass runs per window.
"""

from __future__ import annotations

import cv2
import numpy as np
import numpy.typing as npt

from .colour import HUE_PERIOD, ColourModel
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
#: A blob smaller than this many pixels leaves the estimate as it is.
MIN_AREA = 12


class BlobRefiner:
    """Moves estimates to the centroid of their marker's blob.

    Args:
        model: the colour model (its ``reference`` gives H, S, V per marker).
        window: half-size of the search window, px.
    """

    def __init__(self, model: ColourModel, window: int = WINDOW) -> None:
        self.window = int(window)
        ref = model.reference
        self.hue = ref[:, 0]
        self.min_s = MIN_SATURATION * ref[:, 1]
        self.min_v = MIN_VALUE * ref[:, 2]
        self.usable = ref[:, 1] >= MIN_REFERENCE_SATURATION

    def refine(self, image: Image, centres: npt.ArrayLike, markers: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Refined centres of one camera's markers.

        Args:
            image: the ``(h, w, 3) uint8`` BGR frame.
            centres : (k, 2) float, estimates (corner-origin pixels); nan rows are skipped.
            markers : (k,) int, the marker of each estimate.

        Returns:
            refined : (k, 2) float, the blob centroid, or the estimate where no blob was found.
            area : (k,) float, the blob's pixel count (0 where none).

        Raises:
            ValueError: on arrays of the wrong shape.
        """
        centres = np.asarray(centres, dtype=np.float64)
        markers = np.asarray(markers, dtype=np.intp)
        check_shape(centres, (None, 2), "centres")
        check_shape(markers, (len(centres),), "markers")
        out = centres.copy()
        area = np.zeros(len(centres))
        todo = np.flatnonzero(np.isfinite(centres).all(axis=1) & self.usable[markers])
        if todo.size == 0:
            return out, area
        h, w = image.shape[:2]
        r = self.window
        size = 2 * r + 1
        # Window origins, clipped so every window lies inside the image.
        x0 = np.clip(np.floor(centres[todo, 0]).astype(int) - r, 0, max(w - size, 0))
        y0 = np.clip(np.floor(centres[todo, 1]).astype(int) - r, 0, max(h - size, 0))
        tiles = np.stack([image[y:y + size, x:x + size] for x, y in zip(x0, y0)])  # (t, s, s, 3)
        if tiles.shape[1:3] != (size, size):  # an image smaller than one window
            return out, area
        hsv = cv2.cvtColor(tiles.reshape(-1, size, 3), cv2.COLOR_BGR2HSV).reshape(tiles.shape)
        m = markers[todo]
        dh = np.abs(hsv[..., 0].astype(np.int16) - self.hue[m, None, None].astype(np.int16))
        dh = np.minimum(dh, int(HUE_PERIOD) - dh)
        masks = ((dh <= HUE_TOLERANCE) & (hsv[..., 1] >= self.min_s[m, None, None])
                 & (hsv[..., 2] >= self.min_v[m, None, None])).astype(np.uint8)
        for t, k in enumerate(todo):
            n, labels, stats, cents = cv2.connectedComponentsWithStats(masks[t], connectivity=8)
            if n < 2:
                continue
            local = centres[k] - (x0[t], y0[t])  # estimate in window pixels (corner origin)
            col, row = int(np.clip(local[0], 0, size - 1)), int(np.clip(local[1], 0, size - 1))
            label = labels[row, col]
            if label == 0:  # estimate between blobs: the nearest sizeable one
                sizeable = np.flatnonzero(stats[1:, cv2.CC_STAT_AREA] >= MIN_AREA) + 1
                if sizeable.size == 0:
                    continue
                gaps = np.hypot(*(cents[sizeable] + 0.5 - local).T)
                label = sizeable[int(np.argmin(gaps))]
            if stats[label, cv2.CC_STAT_AREA] < MIN_AREA:
                continue
            out[k] = cents[label] + 0.5 + (x0[t], y0[t])  # pixel centres -> corner origin
            area[k] = stats[label, cv2.CC_STAT_AREA]
        return out, area

"""The marker colour model: HSV + YCrCb features, distance and likelihood.

Method paper sec. 3.2: each pixel is described by
``h = (H, S, V, Y, Cr, Cb)`` (OpenCV 8-bit scales: H in 0..180, the rest in
0..255), compared with a marker's reference ``h0`` by the Euclidean distance
of eq. 2 and turned into a likelihood by the Gaussian of eq. 3.

Three deliberate refinements of eq. 2, all exact for pixels that look like
the marker, so sigma = 30 keeps the paper's meaning:

- hue is an angle: its difference is taken round the circle (at most 90
  OpenCV units), so a red marker at H = 179 matches a pixel at H = 2;
- the hue term is weighted by ``g = min(S, S0) / S0`` (1 when the pixel is
  at least as saturated as the marker, 0 for grey; 0 throughout for a grey
  marker, S0 = 0). Hue is noise for grey or dark-grey pixels; the S term
  still keeps those far from a saturated marker;
- the V and Y terms are weighted by ``value_weight`` and ``luma_weight``
  (default 0.5 each): shading (a marker's side turned from the light)
  scales V and Y directly, and at full weight the darker half of a lit
  sphere or band falls outside 2 sigma, which pulls the estimate toward
  the lit side (a band seen end-on then reads 15 px off its centre). Cr
  and Cb still carry brightness in part, which keeps background clutter
  out. Measured on the simulator's slow scenario (3 seeds): markers within
  15 px of the truth 88-100 % at full weight, >= 99.2 % at 0.5/0.5; at
  0.3/0.5 a pink picture in the background captured a shoulder filter.

Pixels are converted with ``cv2.cvtColor`` laid out as a ``(1, n, 3)``
image: OpenCV converts one long row about 20 times faster than ``n`` rows
of one pixel. :class:`SlotDistance` is the tracker's hot path: the same
distance for many pixels, each against its own marker, in a few OpenCV
calls on 8-bit data (numpy's per-channel arithmetic on interleaved
channels costs several times more).
"""

from __future__ import annotations

import math
from typing import Mapping, Sequence

import cv2
import numpy as np
import numpy.typing as npt

from .markers import MARKERS, parse_colour
from .types import FloatArray, Image

#: Hue is periodic with this period on OpenCV's 8-bit scale.
HUE_PERIOD = 180.0
#: Default weight of the V term of eq. 2 (see the module docstring).
VALUE_WEIGHT = 0.5
#: Default weight of the Y term of eq. 2.
LUMA_WEIGHT = 0.5

F32 = npt.NDArray[np.float32]


def _sq_distance_8u(
    hsv: npt.NDArray[np.uint8],
    ycc: npt.NDArray[np.uint8],
    ref_hsv: npt.NDArray[np.uint8] | tuple[float, ...],
    ref_ycc: npt.NDArray[np.uint8] | tuple[float, ...],
    inv_s0: F32 | float,
    weights: tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]],
) -> F32:
    """Squared eq. 2 (module docstring) with OpenCV on 8-bit HSV and YCrCb images.

    Args:
        hsv, ycc: ``(h, w, 3) uint8`` converted pixels.
        ref_hsv, ref_ycc: the references, an image of the same shape or a
            scalar tuple ``(c0, c1, c2, 0)``.
        inv_s0: ``1 / max(S0, 1)``, ``(h, w) float32`` or a float.
        weights: ``(1, 3)`` channel weights of the squared (H, S, V) and
            (Y, Cr, Cb) differences (the H entry is 0: hue is added apart).

    Returns:
        ``(h, w) float32``.
    """
    a = cv2.absdiff(hsv, ref_hsv)
    b = cv2.absdiff(ycc, ref_ycc)
    d2 = cv2.transform(cv2.multiply(a, a, dtype=cv2.CV_32F), weights[0])  # dS^2 + (w dV)^2
    d2 += cv2.transform(cv2.multiply(b, b, dtype=cv2.CV_32F), weights[1])  # (w dY)^2 + dCr^2 + dCb^2
    dh = cv2.extractChannel(a, 0)
    np.minimum(dh, 180 - dh, out=dh)  # circular hue difference (dh <= 179)
    gdh = cv2.multiply(dh, cv2.extractChannel(cv2.min(hsv, ref_hsv), 1), dtype=cv2.CV_32F)  # dh min(S, S0)
    gdh *= inv_s0  # g dh, g = min(S, S0) / S0
    d2 += gdh * gdh
    return d2


class ColourModel:
    """Reference features of the six markers and the distance to them.

    Args:
        colours: marker name -> sRGB ``(r, g, b)`` (0..255) or ``"#rrggbb"``,
            for all six names of :data:`armcap.markers.MARKERS`.
        value_weight: the weight of the V term of eq. 2 (module docstring).
        luma_weight: the weight of the Y term of eq. 2 (module docstring).

    Raises:
        ValueError: when a marker is missing or a colour is not 3 values.

    Attributes:
        reference: ``(6, 6) float``, H, S, V, Y, Cr, Cb of each marker in
            MARKERS order.
        group: ``(6,) int``, index of each marker's colour among the
            distinct colours (markers sharing a colour share a group).
        group_reference: ``(u, 6) float``, the features of each distinct
            colour.
    """

    def __init__(
        self,
        colours: Mapping[str, Sequence[int] | str],
        value_weight: float = VALUE_WEIGHT,
        luma_weight: float = LUMA_WEIGHT,
    ) -> None:
        if not (value_weight >= 0 and luma_weight >= 0):
            raise ValueError(f"value and luma weights must be >= 0, got {value_weight}, {luma_weight}")
        self.value_weight, self.luma_weight = float(value_weight), float(luma_weight)
        missing = [name for name in MARKERS if name not in colours]
        if missing:
            raise ValueError("colours lack " + ", ".join(missing))
        rgb = np.zeros((len(MARKERS), 3), dtype=np.uint8)
        for i, name in enumerate(MARKERS):
            value = colours[name]
            triple = parse_colour(value, name) if isinstance(value, str) else tuple(value)
            if len(triple) != 3:
                raise ValueError(f"{name}: colour must be (r, g, b), got {value!r}")
            rgb[i] = np.clip(np.round(np.asarray(triple, dtype=float)), 0, 255)
        self.rgb: npt.NDArray[np.uint8] = rgb
        self.reference: FloatArray = self.features(rgb[:, ::-1].copy()).astype(np.float64)
        _, first, inverse = np.unique(rgb, axis=0, return_index=True, return_inverse=True)
        # Number the groups in order of first appearance in MARKERS.
        order = np.argsort(first)
        rank = np.empty_like(order)
        rank[order] = np.arange(len(order))
        self.group: npt.NDArray[np.intp] = rank[inverse.reshape(-1)]
        self.group_reference: FloatArray = self.reference[np.sort(first)]
        self._ref32 = self.reference.astype(np.float32)
        #: (1, 3) weights of squared (H, S, V) and (Y, Cr, Cb) differences, for OpenCV.
        self.channel_weights = (
            np.array([[0.0, 1.0, self.value_weight**2]], np.float32),
            np.array([[self.luma_weight**2, 1.0, 1.0]], np.float32),
        )

    def lit(self, gain: npt.ArrayLike) -> "ColourModel":
        """The same markers under other light: each colour's channels scaled.

        Args:
            gain : (3,) float, BGR gains (1 = the light the colours were taken in).

        Returns:
            a model of the colours ``gain`` times as bright per channel
            (clipped to 8 bits), with the same weights and groups.
        """
        g = np.asarray(gain, dtype=np.float64)
        if g.shape != (3,) or not np.all(g > 0):
            raise ValueError(f"gain must be 3 positive values, got {g}")
        rgb = np.clip(np.round(self.rgb * g[::-1]), 0, 255).astype(int)
        return ColourModel(dict(zip(MARKERS, map(tuple, rgb))), self.value_weight, self.luma_weight)

    def shared_pairs(self) -> list[tuple[int, int]]:
        """Pairs ``(i, j)``, ``i < j``, of markers that share a colour."""
        n = len(self.group)
        return [(i, j) for i in range(n) for j in range(i + 1, n) if self.group[i] == self.group[j]]

    def members(self, marker: int) -> list[int]:
        """Return the markers that share ``marker``'s colour, itself included."""
        return [int(i) for i in np.flatnonzero(self.group == self.group[marker])]

    @staticmethod
    def features(bgr: npt.NDArray[np.uint8]) -> F32:
        """Return the features of some pixels.

        Args:
            bgr: ``(n, 3) uint8`` BGR pixels (any leading shape ``(..., 3)``).

        Returns:
            ``(..., 6) float32``: H, S, V, Y, Cr, Cb.

        Raises:
            ValueError: when the last axis is not 3 or the dtype not uint8.
        """
        arr = np.asarray(bgr)
        if arr.dtype != np.uint8 or arr.ndim < 1 or arr.shape[-1] != 3:
            raise ValueError(f"bgr must be (n, 3) uint8, got {arr.shape} {arr.dtype}")
        row = np.ascontiguousarray(arr.reshape(1, -1, 3))
        out = np.empty((row.shape[1], 6), dtype=np.float32)
        if row.shape[1]:
            out[:, :3] = cv2.cvtColor(row, cv2.COLOR_BGR2HSV)[0]
            out[:, 3:] = cv2.cvtColor(row, cv2.COLOR_BGR2YCrCb)[0]
        return out.reshape(arr.shape[:-1] + (6,))

    def features_image(self, image: Image) -> F32:
        """Return the features of every pixel of an image.

        Args:
            image: ``(h, w, 3) uint8`` BGR.

        Returns:
            ``(h, w, 6) float32``.
        """
        img = np.ascontiguousarray(image)
        if img.dtype != np.uint8 or img.ndim != 3 or img.shape[2] != 3:
            raise ValueError(f"image must be (h, w, 3) uint8, got {img.shape} {img.dtype}")
        out = np.empty(img.shape[:2] + (6,), dtype=np.float32)
        out[..., :3] = cv2.cvtColor(img, cv2.COLOR_BGR2HSV)
        out[..., 3:] = cv2.cvtColor(img, cv2.COLOR_BGR2YCrCb)
        return out

    def sq_distance(self, features: F32, marker: int | npt.NDArray[np.integer]) -> F32:
        """Return the squared eq. 2 distance (see :meth:`distance`)."""
        f = np.asarray(features, dtype=np.float32)
        if f.shape[-1:] != (6,):
            raise ValueError(f"features must be (..., 6), got {f.shape}")
        ref = self._ref32[np.asarray(marker)]  # (..., 6), broadcasts against f
        diff = f - ref
        dh = np.abs(diff[..., :1])
        np.minimum(dh, HUE_PERIOD - dh, out=dh)
        # Hue weight g = min(S, S0) / S0 (1 for marker-like pixels, 0 for grey).
        s0 = ref[..., 1:2]
        dh *= np.minimum(f[..., 1:2], s0) / np.maximum(s0, 1.0)
        diff[..., :1] = dh
        diff[..., 2:3] *= np.float32(self.value_weight)
        diff[..., 3:4] *= np.float32(self.luma_weight)
        np.square(diff, out=diff)
        return diff.sum(axis=-1)

    def distance(self, features: F32, marker: int | npt.NDArray[np.integer]) -> F32:
        """Return the distance of eq. 2 from features to a marker's reference.

        Hue is compared round the circle and weighted by saturation (module
        docstring).

        Args:
            features: ``(..., 6)`` H, S, V, Y, Cr, Cb.
            marker: a marker index, or an int array broadcasting against
                ``features[..., 0]``.

        Returns:
            ``(...) float32``.

        Raises:
            ValueError: when the last axis is not 6.
        """
        return np.sqrt(self.sq_distance(features, marker))

    @staticmethod
    def likelihood(distance: npt.ArrayLike, sigma: float = 30.0) -> FloatArray:
        """Return eq. 3: the normal density N(0, sigma^2) at ``distance``.

        The paper writes the constant as ``1 / sqrt(2 pi sigma)``; the
        normal density ``1 / (sqrt(2 pi) sigma)`` is used here. The constant
        cancels in the normalised weights (eq. 4).

        Args:
            distance: any shape.
            sigma: the standard deviation (the paper: 30).

        Raises:
            ValueError: when sigma is not positive.
        """
        if not sigma > 0:
            raise ValueError(f"sigma must be positive, got {sigma}")
        d = np.asarray(distance, dtype=np.float64)
        return np.exp(-0.5 * (d / sigma) ** 2) / (math.sqrt(2.0 * math.pi) * sigma)

    def sq_distance_image(self, image: Image, marker: int) -> F32:
        """Return the squared eq. 2 distance of every pixel of a BGR image.

        Same values as :meth:`sq_distance` of :meth:`features_image`, by the
        faster 8-bit OpenCV path.

        Args:
            image: ``(h, w, 3) uint8`` BGR.
            marker: the marker index.

        Returns:
            ``(h, w) float32``.
        """
        img = np.ascontiguousarray(image)
        if img.dtype != np.uint8 or img.ndim != 3 or img.shape[2] != 3:
            raise ValueError(f"image must be (h, w, 3) uint8, got {img.shape} {img.dtype}")
        ref = np.rint(self.reference[marker])
        return _sq_distance_8u(
            cv2.cvtColor(img, cv2.COLOR_BGR2HSV),
            cv2.cvtColor(img, cv2.COLOR_BGR2YCrCb),
            (float(ref[0]), float(ref[1]), float(ref[2]), 0.0),
            (float(ref[3]), float(ref[4]), float(ref[5]), 0.0),
            float(1.0 / max(ref[1], 1.0)),
            self.channel_weights,
        )

    def distance_image(self, image: Image | F32, marker: int) -> F32:
        """Return the eq. 2 distance of every pixel of an image to a marker.

        Args:
            image: ``(h, w, 3) uint8`` BGR, or ``(h, w, 6)`` features from
                :meth:`features_image` (to share one conversion between
                markers).
            marker: the marker index.

        Returns:
            ``(h, w) float32``.
        """
        if image.shape[-1] == 6:
            return self.distance(image, marker)  # type: ignore[arg-type]
        return np.sqrt(self.sq_distance_image(image, marker))  # type: ignore[arg-type]

    def mask(self, image: Image | F32, marker: int, threshold: float) -> npt.NDArray[np.bool_]:
        """Return the candidate pixels of a marker: distance below a threshold.

        Args:
            image: ``(h, w, 3) uint8`` BGR or ``(h, w, 6)`` features.
            marker: the marker index.
            threshold: the largest eq. 2 distance still counted.

        Returns:
            ``(h, w) bool``.
        """
        if image.shape[-1] == 6:
            d2 = self.sq_distance(image, marker)  # type: ignore[arg-type]
        else:
            d2 = self.sq_distance_image(image, marker)  # type: ignore[arg-type]
        return d2 < np.float32(threshold) ** 2


class SlotDistance:
    """Eq. 2 (squared) for ``K`` slots of ``n`` pixels, slot ``k`` against its own marker.

    Equal to :meth:`ColourModel.sq_distance` (up to float32 rounding of the
    hue weight), computed with OpenCV on 8-bit data: the references are
    whole 8-bit values, as they come from ``cvtColor`` of an 8-bit colour.

    Args:
        model: the colour model, or one per slot (e.g. each camera's, lit by
            its own light).
        markers: ``(K,) int`` the marker of each slot.
        n: pixels per slot.
    """

    def __init__(self, model: ColourModel | Sequence[ColourModel], markers: npt.ArrayLike, n: int) -> None:
        mk = np.asarray(markers, dtype=np.intp)
        models = [model] * mk.size if isinstance(model, ColourModel) else list(model)
        if len(models) != mk.size:
            raise ValueError(f"need one model per slot ({mk.size}), got {len(models)}")
        ref = np.rint([m.reference[k] for m, k in zip(models, mk)]).astype(np.uint8).reshape(mk.size, 6)
        model = models[0]
        self.n = int(n)
        self._hsv = np.ascontiguousarray(np.broadcast_to(ref[:, None, :3], (mk.size, n, 3)))
        self._ycc = np.ascontiguousarray(np.broadcast_to(ref[:, None, 3:], (mk.size, n, 3)))
        inv = 1.0 / np.maximum(ref[:, 1].astype(np.float32), 1.0)
        self._inv_s0 = np.ascontiguousarray(np.broadcast_to(inv[:, None], (mk.size, n)), dtype=np.float32)
        self._weights = model.channel_weights

    def __call__(self, pixels: npt.NDArray[np.uint8], slots: npt.NDArray[np.intp] | None = None) -> F32:
        """Return the squared eq. 2 distances.

        Args:
            pixels: ``(1, m, 3) uint8`` BGR, the ``n`` pixels of each slot in
                turn (``m = n * len(slots)``).
            slots: ``(s,) int`` the slots, in the order of ``pixels``
                (default all ``K``).

        Returns:
            ``(m,) float32``.
        """
        if slots is None:
            rh, ry, inv = self._hsv, self._ycc, self._inv_s0
        else:
            rh, ry, inv = self._hsv[slots], self._ycc[slots], self._inv_s0[slots]
        m = pixels.shape[1]
        rh, ry, inv = rh.reshape(1, m, 3), ry.reshape(1, m, 3), inv.reshape(1, m)
        hsv = cv2.cvtColor(pixels, cv2.COLOR_BGR2HSV)
        ycc = cv2.cvtColor(pixels, cv2.COLOR_BGR2YCrCb)
        d2 = _sq_distance_8u(hsv, ycc, rh, ry, inv, self._weights)
        return d2.reshape(m)

"""A cluttered room behind the performer, one per camera, seeded.

Wall, window, shelves with books, posters, a lamp, a cabinet and a monitor
edge, in varied colours and textures, none of them close to a marker colour:
every colour is drawn by :func:`clear_colour`, and :func:`clear_of_markers`
finally desaturates any pixel that still lies near a marker colour in HSV
(:func:`near_markers`).
"""

from __future__ import annotations

from typing import Iterable

import cv2
import numpy as np

from ..markers import REFERENCE_COLOURS, parse_colour
from ..types import BoolArray, Image

#: Hue (degrees), saturation and value (0..1) bounds of "near a marker colour".
NEAR_HUE, NEAR_SAT, NEAR_VAL = 30.0, 0.25, 0.2


def _marker_hsv(colours: Iterable[str]) -> np.ndarray:
    rgb = np.array([parse_colour(c) for c in colours], np.uint8)
    return cv2.cvtColor(rgb[None, :, ::-1], cv2.COLOR_BGR2HSV_FULL)[0].astype(float)


_MARKERS_HSV = _marker_hsv(sorted(set(REFERENCE_COLOURS.values())))


def near_markers(bgr: Image, markers_hsv: np.ndarray = _MARKERS_HSV) -> BoolArray:
    """Pixels whose colour is near a marker colour.

    Near means: hue within :data:`NEAR_HUE` degrees of a marker's, and
    saturated and bright enough (above :data:`NEAR_SAT`, :data:`NEAR_VAL`)
    for the hue to mean something.

    Args:
        bgr : (..., 3) uint8.
        markers_hsv : (k, 3) float, marker colours in OpenCV full-range HSV.

    Returns:
        (...) bool.
    """
    shape = bgr.shape[:-1]
    hsv = cv2.cvtColor(np.ascontiguousarray(bgr.reshape(-1, 1, 3)), cv2.COLOR_BGR2HSV_FULL).reshape(-1, 3)
    hue = hsv[:, 0].astype(float) * (360.0 / 256.0)
    near = np.zeros(len(hsv), bool)
    for mh in markers_hsv[:, 0] * (360.0 / 256.0):
        d = np.abs((hue - mh + 180.0) % 360.0 - 180.0)
        near |= d < NEAR_HUE
    near &= (hsv[:, 1] > NEAR_SAT * 255) & (hsv[:, 2] > NEAR_VAL * 255)
    return near.reshape(shape)


def clear_colour(rng: np.random.Generator, sat: tuple[float, float] = (0.05, 0.5),
                 val: tuple[float, float] = (0.25, 0.85)) -> tuple[int, int, int]:
    """A random BGR colour that is not near any marker colour."""
    for _ in range(200):
        hsv = np.array([[[rng.uniform(0, 256), rng.uniform(*sat) * 255, rng.uniform(*val) * 255]]], np.uint8)
        bgr = cv2.cvtColor(hsv, cv2.COLOR_HSV2BGR_FULL)
        if not near_markers(bgr)[0, 0]:
            return tuple(int(c) for c in bgr[0, 0])  # type: ignore[return-value]
    return (128, 128, 128)


def clear_of_markers(img: Image) -> Image:
    """Desaturate, in place, the pixels of ``img`` (h, w, 3) uint8 near a marker colour; returns ``img``."""
    near = near_markers(img)
    if near.any():
        hsv = cv2.cvtColor(img, cv2.COLOR_BGR2HSV_FULL)
        hsv[..., 1][near] = int(NEAR_SAT * 255 * 0.7)
        img[near] = cv2.cvtColor(hsv, cv2.COLOR_HSV2BGR_FULL)[near]
    return img


def _shade(img: Image, rng: np.random.Generator, x0: int, y0: int, x1: int, y1: int, colour: tuple[int, int, int],
           grain: float = 6.0) -> None:
    """Fill a rectangle with ``colour`` plus a soft vertical gradient and grain."""
    h, w = img.shape[:2]
    x0, x1, y0, y1 = max(x0, 0), min(x1, w), max(y0, 0), min(y1, h)
    if x1 <= x0 or y1 <= y0:
        return
    ramp = np.linspace(1.06, 0.92, y1 - y0)[:, None, None]
    noise = rng.normal(0.0, grain, (y1 - y0, x1 - x0, 1))
    img[y0:y1, x0:x1] = np.clip(np.array(colour, float) * ramp + noise, 0, 255).astype(np.uint8)


def room(rng: np.random.Generator, size: tuple[int, int]) -> Image:
    """A room image of ``size`` (w, h) as BGR uint8 (h, w, 3)."""
    w, h = size
    img = np.zeros((h, w, 3), np.uint8)
    wall = clear_colour(rng, (0.03, 0.22), (0.55, 0.85))
    _shade(img, rng, 0, 0, w, h, wall, 3.0)
    # large low-frequency light falloff across the wall
    yy, xx = np.mgrid[0:h, 0:w]
    lx, ly = rng.uniform(0.2, 0.8) * w, rng.uniform(-0.3, 0.2) * h
    fall = 1.0 - 0.35 * np.clip(np.hypot(xx - lx, yy - ly) / (1.2 * w), 0, 1)
    img[:] = np.clip(img * fall[..., None], 0, 255).astype(np.uint8)

    side = rng.choice([-1, 1])  # the window on one side, shelves on the other
    # window
    wx = int(w * (0.62 if side > 0 else 0.05) + rng.uniform(-0.04, 0.04) * w)
    wy, ww, wh = int(h * rng.uniform(0.06, 0.15)), int(w * rng.uniform(0.26, 0.33)), int(h * rng.uniform(0.35, 0.45))
    frame = clear_colour(rng, (0.0, 0.08), (0.75, 0.95))
    _shade(img, rng, wx - 8, wy - 8, wx + ww + 8, wy + wh + 8, frame, 2.0)
    sky = clear_colour(rng, (0.05, 0.2), (0.8, 0.97))
    _shade(img, rng, wx, wy, wx + ww, wy + wh, sky, 2.0)
    for _ in range(int(rng.integers(2, 5))):  # distant buildings
        bx = wx + int(rng.uniform(0, 0.8) * ww)
        bw, bh = int(rng.uniform(0.1, 0.3) * ww), int(rng.uniform(0.2, 0.6) * wh)
        _shade(img, rng, bx, wy + wh - bh, min(bx + bw, wx + ww), wy + wh, clear_colour(rng, (0.0, 0.15), (0.45, 0.7)), 3.0)
    cv2.rectangle(img, (wx + ww // 2 - 3, wy), (wx + ww // 2 + 3, wy + wh), frame, -1)
    cv2.rectangle(img, (wx, wy + wh // 2 - 3), (wx + ww, wy + wh // 2 + 3), frame, -1)

    # shelves with books
    sx = int(w * (0.04 if side > 0 else 0.6) + rng.uniform(-0.03, 0.03) * w)
    sw = int(w * rng.uniform(0.3, 0.36))
    board = clear_colour(rng, (0.1, 0.45), (0.3, 0.6))
    for level in range(int(rng.integers(2, 4))):
        y = int(h * (0.2 + 0.2 * level) + rng.uniform(-8, 8))
        x = sx + int(rng.uniform(0, 12))
        while x < sx + sw - 10:
            bw, bh = int(rng.uniform(7, 22)), int(rng.uniform(0.08, 0.15) * h)
            book = clear_colour(rng, (0.1, 0.6), (0.2, 0.8))
            lean = int(rng.uniform(-1, 1) * 4) if rng.uniform() < 0.15 else 0
            pts = np.array([[x, y], [x + bw, y], [x + bw + lean, y - bh], [x + lean, y - bh]], np.int32)
            cv2.fillConvexPoly(img, pts, book)
            if rng.uniform() < 0.6:
                cv2.line(img, (x + 2, y - bh // 2), (x + bw - 2, y - bh // 2), clear_colour(rng), 1)
            x += bw + int(rng.uniform(0, 4))
            if rng.uniform() < 0.08:
                x += int(rng.uniform(15, 40))
        _shade(img, rng, sx - 6, y, sx + sw + 6, y + 9, board, 4.0)

    # posters
    for _ in range(int(rng.integers(1, 3))):
        px, py = int(rng.uniform(0.3, 0.62) * w), int(rng.uniform(0.05, 0.3) * h)
        pw, ph = int(rng.uniform(0.1, 0.16) * w), int(rng.uniform(0.16, 0.26) * h)
        _shade(img, rng, px - 3, py - 3, px + pw + 3, py + ph + 3, clear_colour(rng, (0.0, 0.1), (0.15, 0.4)), 1.0)
        _shade(img, rng, px, py, px + pw, py + ph, clear_colour(rng, (0.0, 0.4), (0.5, 0.9)), 2.0)
        for _ in range(int(rng.integers(2, 6))):
            c = clear_colour(rng, (0.2, 0.6), (0.3, 0.8))
            if rng.uniform() < 0.5:
                cv2.circle(img, (px + int(rng.uniform(0.2, 0.8) * pw), py + int(rng.uniform(0.2, 0.8) * ph)),
                           int(rng.uniform(0.08, 0.25) * pw), c, -1, cv2.LINE_AA)
            else:
                cv2.rectangle(img, (px + int(rng.uniform(0.05, 0.5) * pw), py + int(rng.uniform(0.05, 0.7) * ph)),
                              (px + int(rng.uniform(0.5, 0.95) * pw), py + int(rng.uniform(0.7, 0.95) * ph)), c, -1)

    # lamp: stand and shade, warm
    lx = int(w * (0.85 if side < 0 else 0.12) + rng.uniform(-0.04, 0.04) * w)
    ly = int(h * rng.uniform(0.3, 0.42))
    cv2.line(img, (lx, ly), (lx + int(rng.uniform(-10, 10)), h), clear_colour(rng, (0.0, 0.1), (0.1, 0.3)), 4)
    shade_c = clear_colour(rng, (0.15, 0.45), (0.75, 0.95))
    pts = np.array([[lx - 22, ly], [lx + 22, ly], [lx + 14, ly - 34], [lx - 14, ly - 34]], np.int32)
    cv2.fillConvexPoly(img, pts, shade_c, cv2.LINE_AA)

    # cabinet low on the far side, monitor edge at the bottom corner
    cx0 = int(w * (0.0 if side < 0 else 0.72))
    _shade(img, rng, cx0, int(h * 0.62), cx0 + int(w * 0.28), h, clear_colour(rng, (0.05, 0.4), (0.25, 0.55)), 5.0)
    mx = int(w * rng.uniform(0.0, 0.08)) if rng.uniform() < 0.5 else int(w * rng.uniform(0.82, 0.9))
    my = int(h * rng.uniform(0.58, 0.7))
    _shade(img, rng, mx, my, mx + int(w * 0.16), h, (22, 22, 24), 2.0)
    _shade(img, rng, mx + 6, my + 6, mx + int(w * 0.16) - 6, h, clear_colour(rng, (0.0, 0.15), (0.12, 0.3)), 2.0)
    img = cv2.GaussianBlur(img, (3, 3), 0.7)
    return clear_of_markers(img)

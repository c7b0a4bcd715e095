"""Rendering one camera's view: z-buffered primitives over a static room.

The scene is rendered through an ideal pinhole onto a canvas a little larger
than the image (so that barrel distortion has pixels to pull in), each
primitive cast only inside its projected bounding box, with a per-pixel
depth test against a z-buffer that starts as the static scene (the room at
infinity, the desk top at its depth). An ID buffer from the same test
records which marker each pixel shows. The canvas is then distorted with
one :func:`cv2.remap` (a map computed once from :func:`cv2.undistortPoints`, iterated to convergence)
and sensor noise is added.
"""

from __future__ import annotations

import cv2
import numpy as np

from ..types import FloatArray, Image
from . import raycast
from .body import Primitive
from .camera import SimCamera

#: World light direction (toward the light: above, in front, a little to the left), ambient and diffuse.
LIGHT = np.array([0.35, 0.75, 0.9]) / np.linalg.norm([0.35, 0.75, 0.9])
AMBIENT, DIFFUSE = 0.42, 0.68
NO_MARKER, BACKGROUND = -1, -2


class Desk:
    """The desk top in front of the performer: y = ``top`` metres, z from ``near`` to ``far``, |x| < ``half``."""

    def __init__(self, colour: tuple[int, int, int], top: float = -0.42, near: float = 0.12, far: float = 0.9,
                 half: float = 1.1) -> None:
        self.colour, self.top, self.near, self.far, self.half = colour, top, near, far, half


class Renderer:
    """Renders primitives for one camera.

    Args:
        camera: the camera.
        room: a function (w, h) -> BGR room image for a canvas of that size.
        desk: the desk, or None.
        step: ray spacing in pixels (2 for a quarter-resolution ID pass).
    """

    def __init__(self, camera: SimCamera, room: "callable", desk: Desk | None, step: int = 1) -> None:
        self.camera = camera
        w, h = camera.size
        K, dist = camera.K, camera.dist
        grid = np.stack(np.meshgrid(np.arange(w, dtype=np.float64), np.arange(h, dtype=np.float64)), -1)
        ideal = cv2.undistortPoints(grid.reshape(-1, 1, 2), K, dist, None, None, K,
                                    (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 40, 1e-6)).reshape(h, w, 2)
        self.pad = (int(np.ceil(max(0.0, -ideal[..., 0].min(), ideal[..., 0].max() - (w - 1)))) + 2,
                    int(np.ceil(max(0.0, -ideal[..., 1].min(), ideal[..., 1].max() - (h - 1)))) + 2)
        px, py = self.pad
        self.canvas_size = (w + 2 * px, h + 2 * py)
        cw, ch = self.canvas_size
        self.map1, self.map2 = cv2.convertMaps((ideal[..., 0] + px).astype(np.float32),
                                               (ideal[..., 1] + py).astype(np.float32), cv2.CV_16SC2)
        self.step = step
        us = np.arange(0, cw, step, dtype=np.float64)
        vs = np.arange(0, ch, step, dtype=np.float64)
        x = (us - (K[0, 2] + px)) / K[0, 0]
        y = (vs - (K[1, 2] + py)) / K[1, 1]
        rays = np.empty((len(vs), len(us), 3))
        rays[..., 0], rays[..., 1], rays[..., 2] = x[None, :], y[:, None], 1.0
        rays /= np.linalg.norm(rays, axis=-1, keepdims=True)
        self.rays = rays.astype(np.float32)
        self.light = camera.R @ LIGHT
        self.depth0 = np.full(self.rays.shape[:2], np.inf, np.float32)
        self.background = room(cw, ch)[::step, ::step].copy() if room is not None else \
            np.zeros(self.rays.shape[:2] + (3,), np.uint8)
        if desk is not None:
            self._add_desk(desk)

    def _add_desk(self, desk: Desk) -> None:
        """Put the desk top into the static depth and colour, with a wood-like grain."""
        d_world = self.rays @ self.camera.R.astype(np.float32)  # camera -> world directions
        c = self.camera.centre
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (desk.top - c[1]) / d_world[..., 1]
        p = c + t[..., None] * d_world
        on = (t > 0) & (np.abs(p[..., 0]) < desk.half) & (p[..., 2] > desk.near) & (p[..., 2] < desk.far)
        grain = 1.0 + 0.05 * np.sin(p[..., 0] * 90.0 + 3.0 * np.sin(p[..., 2] * 7.0)) - 0.1 * (p[..., 2] - desk.near)
        col = np.clip(np.array(desk.colour, float)[None, None] * grain[..., None], 0, 255).astype(np.uint8)
        self.depth0[on] = t[on]
        self.background[on] = col[on]

    def _bbox(self, corners: FloatArray) -> tuple[int, int, int, int] | None:
        """Ray-grid index box (x0, x1, y0, y1) of camera-frame points (k, 3), or None if unseen."""
        if np.any(corners[:, 2] < 0.05):
            return None
        K = self.camera.K
        px, py = self.pad
        u = corners[:, 0] / corners[:, 2] * K[0, 0] + K[0, 2] + px
        v = corners[:, 1] / corners[:, 2] * K[1, 1] + K[1, 2] + py
        gh, gw = self.rays.shape[:2]
        x0, x1 = max(int(np.floor(u.min() / self.step)), 0), min(int(np.ceil(u.max() / self.step)) + 1, gw)
        y0, y1 = max(int(np.floor(v.min() / self.step)), 0), min(int(np.ceil(v.max() / self.step)) + 1, gh)
        return (x0, x1, y0, y1) if x1 > x0 and y1 > y0 else None

    def _cast(self, prim: Primitive) -> tuple[tuple[int, int, int, int], np.ndarray, np.ndarray] | None:
        """Camera-frame ray cast of one primitive: its box, t and n.L inside it."""
        R, t = self.camera.R, self.camera.t
        a = R @ prim.a + t
        if prim.kind == "ellipsoid":
            axes = prim.axes @ R.T
            ext = np.sqrt((axes ** 2).sum(axis=0))
            lo, hi = a - ext, a + ext
        else:
            b = R @ prim.b + t
            lo, hi = np.minimum(a, b) - prim.r, np.maximum(a, b) + prim.r
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
        box = self._bbox(corners)
        if box is None:
            return None
        x0, x1, y0, y1 = box
        d = self.rays[y0:y1, x0:x1]
        if prim.kind == "ellipsoid":
            tt, ndl = raycast.ellipsoid(d, a, axes, self.light)
        elif prim.kind == "capsule":
            tt, ndl = raycast.capsule(d, a, b, prim.r, self.light)
        else:
            tt, ndl = raycast.cylinder(d, a, b, prim.r, self.light)
        return box, tt, ndl

    def render(self, prims: list[Primitive], shade: bool = True) -> tuple[Image | None, np.ndarray, dict[int, int]]:
        """Render primitives over the static scene.

        Args:
            prims: the solids, any order (the z-buffer sorts them out).
            shade: False for the ID buffer only.

        Returns:
            canvas : (H, W, 3) uint8 BGR pinhole image (None when not shaded);
            ids : (H, W) int8, the marker each pixel shows, -1 another part of
            the body, -2 the room or desk;
            area: marker index -> its unoccluded projected area in ray pixels.
        """
        zbuf = self.depth0.copy()
        ids = np.full(zbuf.shape, BACKGROUND, np.int8)
        canvas = self.background.copy() if shade else None
        area: dict[int, int] = {}
        for prim in prims:
            cast = self._cast(prim)
            if cast is None:
                if prim.marker >= 0:
                    area[prim.marker] = 0
                continue
            (x0, x1, y0, y1), tt, ndl = cast
            zs = zbuf[y0:y1, x0:x1]
            win = tt < zs
            if prim.marker >= 0:
                area[prim.marker] = int(np.count_nonzero(np.isfinite(tt)))
            np.copyto(zs, tt, where=win)
            ids[y0:y1, x0:x1][win] = prim.marker
            if canvas is not None:
                light = np.float32(AMBIENT) + np.float32(DIFFUSE) * np.maximum(ndl, np.float32(0.0))
                bgr = np.array(prim.colour[::-1], np.float32)
                col = np.minimum(light[..., None] * bgr, np.float32(255.0)).astype(np.uint8)
                np.copyto(canvas[y0:y1, x0:x1], col, where=win[..., None])
        return canvas, ids, area

    def finish(self, canvas: Image, noise: Image | None = None) -> Image:
        """Distort a canvas into the camera image and add noise.

        Args:
            canvas : (H, W, 3) uint8 from :meth:`render` (step 1).
            noise : (h, w, 3) uint8 noise biased by 8 (value 8 = no change), or None.

        Returns:
            (h, w, 3) uint8 BGR.
        """
        img = cv2.remap(canvas, self.map1, self.map2, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        if noise is not None:
            img = cv2.subtract(cv2.add(img, noise), 8)
        return img

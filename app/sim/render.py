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

import math
from dataclasses import dataclass
from typing import Callable, Sequence

import cv2
import numpy as np

from ..types import FloatArray, Image
from . import raycast
from .body import Primitive
from .camera import SimCamera

#: World light direction (toward the light: above, in front, a little to the left), ambient and diffuse.
LIGHT = np.array([0.35, 0.75, 0.9]) / np.linalg.norm([0.35, 0.75, 0.9])
AMBIENT, DIFFUSE = 0.42, 0.68
BACKGROUND = -2


class Desk:
    """The desk top in front of the performer: y = ``top`` metres, z from ``near`` to ``far``, |x| < ``half``."""

    def __init__(self, colour: tuple[int, int, int], top: float = -0.42, near: float = 0.12, far: float = 0.9,
                 half: float = 1.1) -> None:
        self.colour, self.top, self.near, self.far, self.half = colour, top, near, far, half


@dataclass
class Layer:
    """A z-buffered render: depth, palette index and n.L per ray pixel, and where it drew.

    Attributes:
        z : (H, W) float32 distance along each ray (inf = room).
        pid : (H, W) int16 palette index of the nearest solid, -2 the room or desk.
        shade : (H, W) float32 n.L of that surface point.
        area: marker index -> its unoccluded projected area in ray pixels.
        region: (x0, x1, y0, y1) box round everything drawn, or None.
    """

    z: np.ndarray
    pid: np.ndarray
    shade: np.ndarray
    area: dict[int, int]
    region: tuple[int, int, int, int] | None

    def grow(self, box: tuple[int, int, int, int]) -> None:
        """Extend :attr:`region` to cover ``box``."""
        r = self.region
        self.region = box if r is None else (min(r[0], box[0]), max(r[1], box[1]), min(r[2], box[2]), max(r[3], box[3]))


class Renderer:
    """Renders primitives for one camera.

    Args:
        camera: the camera.
        room: a function (w, h) -> BGR room image for a canvas of that size.
        desk: the desk, or None.
        step: ray spacing in pixels (2 for a quarter-resolution ID pass).
        props: static solids in the room (world metres), drawn once into the static scene.
    """

    def __init__(self, camera: SimCamera, room: Callable[[int, int], Image] | None, desk: Desk | None, step: int = 1,
                 props: Sequence[Primitive] = ()) -> None:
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
        self.planes = tuple(np.ascontiguousarray(self.rays[..., k]) for k in range(3))
        self.light = camera.R @ LIGHT
        self.depth0 = np.full(self.rays.shape[:2], np.inf, np.float32)
        self.background = room(cw, ch)[::step, ::step].copy() if room is not None else \
            np.zeros(self.rays.shape[:2] + (3,), np.uint8)
        if desk is not None:
            self._add_desk(desk)
        if props:
            self._add_props(list(props))

    def _add_props(self, props: list[Primitive]) -> None:
        """Draw static solids (shaded, z-buffered) into the static depth and colour."""
        lay = self.layer(props)
        canvas = self.compose(lay, self.palette([p.colour for p in props]))
        drawn = lay.pid >= 0
        self.background[drawn] = canvas[drawn]
        self.depth0 = lay.z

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

    def _box(self, centre: FloatArray, axes: FloatArray) -> tuple[int, int, int, int] | None:
        """Exact ray-grid index box (x0, x1, y0, y1) of an ellipsoid's projection, or None if unseen.

        Args:
            centre : (3,) float, camera frame.
            axes : (3, 3) float, semi-axis vectors as rows, camera frame.

        The tangent planes ``X = x Z`` of the ellipsoid satisfy
        ``pi^T Q* pi = 0`` with the dual quadric ``Q* = A^T A - c c^T``.
        """
        S = axes.T @ axes - np.outer(centre, centre)
        if S[2, 2] >= 0:  # the camera is inside or beside the solid
            return None
        K = self.camera.K
        px, py = self.pad
        out = []
        for i, (f, c0, p) in enumerate(((K[0, 0], K[0, 2], px), (K[1, 1], K[1, 2], py))):
            disc = S[i, 2] ** 2 - S[i, i] * S[2, 2]
            root = np.sqrt(max(disc, 0.0))
            lo, hi = sorted(((S[i, 2] + root) / S[2, 2], (S[i, 2] - root) / S[2, 2]))
            out += [(lo * f + c0 + p) / self.step, (hi * f + c0 + p) / self.step]
        gh, gw = self.rays.shape[:2]
        x0, x1 = max(int(np.floor(out[0])) - 1, 0), min(int(np.ceil(out[1])) + 2, gw)
        y0, y1 = max(int(np.floor(out[2])) - 1, 0), min(int(np.ceil(out[3])) + 2, gh)
        return (x0, x1, y0, y1) if x1 > x0 and y1 > y0 else None

    def _boxes(self, prim: Primitive, a: FloatArray, b: FloatArray | None,
               axes: FloatArray | None) -> list[tuple[int, int, int, int]]:
        """Index boxes covering a primitive: one for an ellipsoid, one per piece of a long limb."""
        if prim.kind == "ellipsoid":
            box = self._box(a, axes)
            return [] if box is None else [box]
        pieces = 2 if prim.kind == "capsule" and np.linalg.norm(b - a) > 4 * prim.r else 1
        ends = [a + (b - a) * k / pieces for k in range(pieces + 1)]
        spheres = [self._sphere_box(p, prim.r) for p in ends]
        boxes = []
        for ba, bb in zip(spheres[:-1], spheres[1:]):
            if ba is None or bb is None:
                continue
            boxes.append((min(ba[0], bb[0]), max(ba[1], bb[1]), min(ba[2], bb[2]), max(ba[3], bb[3])))
        return boxes

    def _sphere_box(self, c: FloatArray, r: float) -> tuple[int, int, int, int] | None:
        """:meth:`_box` of a sphere (centre c (3,) camera frame, radius r), in plain floats."""
        cx, cy, cz = float(c[0]), float(c[1]), float(c[2])
        den = cz * cz - r * r
        if cz <= 0 or den <= 0:
            return None
        K = self.camera.K
        px, py = self.pad
        gh, gw = self.rays.shape[:2]
        out = []
        for q, f, c0, p in ((cx, K[0, 0], K[0, 2], px), (cy, K[1, 1], K[1, 2], py)):
            root = r * math.sqrt(max(q * q + cz * cz - r * r, 0.0))
            out += [((q * cz - root) / den * f + c0 + p) / self.step, ((q * cz + root) / den * f + c0 + p) / self.step]
        x0, x1 = max(int(math.floor(out[0])) - 1, 0), min(int(math.ceil(out[1])) + 2, gw)
        y0, y1 = max(int(math.floor(out[2])) - 1, 0), min(int(math.ceil(out[3])) + 2, gh)
        return (x0, x1, y0, y1) if x1 > x0 and y1 > y0 else None

    def layer(self, prims: list[Primitive], base: "Layer | None" = None, offset: int = 0,
              count: bool = False) -> "Layer":
        """Z-buffer primitives over the static scene (or over ``base``).

        Args:
            prims: the solids, any order (the z-buffer sorts them out).
            base: a layer to draw over (copied), e.g. the cached torso.
            offset: the index of ``prims[0]`` in the caller's palette.
            count: whether to count each marker's unoccluded area (``Layer.area``).

        Returns:
            the new layer.
        """
        if base is None:
            out = Layer(self.depth0.copy(), np.full(self.depth0.shape, BACKGROUND, np.int16),
                        np.zeros(self.depth0.shape, np.float32), {}, None)
        else:
            out = Layer(base.z.copy(), base.pid.copy(), base.shade.copy(), dict(base.area), base.region)
        R, t = self.camera.R, self.camera.t
        with np.errstate(invalid="ignore", divide="ignore"):
            for k, prim in enumerate(prims):
                self._draw(out, prim, offset + k, R @ prim.a + t, None if prim.b is None else R @ prim.b + t,
                           None if prim.axes is None else prim.axes @ R.T, count)
        return out

    def _draw(self, out: "Layer", prim: Primitive, index: int, a: FloatArray, b: FloatArray | None,
              axes: FloatArray | None, count: bool) -> None:
        """Cast one primitive (camera-frame a, b, axes) into ``out`` with the depth test."""
        boxes = self._boxes(prim, a, b, axes)
        if count and prim.marker >= 0:
            out.area.setdefault(prim.marker, 0)
        for x0, x1, y0, y1 in boxes:
            d = tuple(p[y0:y1, x0:x1] for p in self.planes)
            if prim.kind == "ellipsoid":
                tt, ndl = raycast.ellipsoid(d, a, axes, self.light)
            elif prim.kind == "capsule":
                tt, ndl = raycast.capsule(d, a, b, prim.r, self.light)
            else:
                tt, ndl = raycast.cylinder(d, a, b, prim.r, self.light)
            zs = out.z[y0:y1, x0:x1]
            win = tt < zs
            if count and prim.marker >= 0:
                out.area[prim.marker] += int(np.count_nonzero(np.isfinite(tt)))
            np.copyto(zs, tt, where=win)
            np.copyto(out.pid[y0:y1, x0:x1], np.int16(index), where=win)
            np.copyto(out.shade[y0:y1, x0:x1], ndl, where=win)
            out.grow((x0, x1, y0, y1))

    def compose(self, layer: "Layer", lut: np.ndarray) -> Image:
        """Shade a layer's body pixels over the room: the pinhole canvas (H, W, 3) uint8 BGR.

        Lambert shading, ``AMBIENT + DIFFUSE * max(n.L, 0)`` times the colour.

        Args:
            layer: from :meth:`layer`.
            lut : (1, 256, 3) uint8, BGR colour of palette index ``i`` at ``i + 2``.
        """
        canvas = self.background.copy()
        if layer.region is None:
            return canvas
        x0, x1, y0, y1 = layer.region
        idx = (layer.pid[y0:y1, x0:x1] + 2).astype(np.uint8)
        col = cv2.LUT(cv2.merge([idx, idx, idx]), lut)
        top = AMBIENT + DIFFUSE
        light = cv2.convertScaleAbs(cv2.max(layer.shade[y0:y1, x0:x1], 0.0), alpha=DIFFUSE * 255.0 / top,
                                    beta=AMBIENT * 255.0 / top)
        lit = cv2.multiply(col, cv2.merge([light, light, light]), scale=top / 255.0)
        cv2.copyTo(lit, (idx >= 2).view(np.uint8), canvas[y0:y1, x0:x1])
        return canvas

    @staticmethod
    def palette(colours: list[tuple[int, int, int]]) -> np.ndarray:
        """The LUT of :meth:`compose` for primitives' RGB colours in palette order."""
        lut = np.zeros((1, 256, 3), np.uint8)
        lut[0, 2:2 + len(colours)] = np.array([c[::-1] for c in colours], np.uint8)
        return lut

    def ids(self, prims: list[Primitive]) -> tuple[np.ndarray, dict[int, int]]:
        """The marker ID buffer (H, W) int8 (-1 other body parts, -2 room or desk) and unoccluded areas.

        Returns:
            ids, and marker index -> its unoccluded projected area in ray pixels.
        """
        lay = self.layer(prims, count=True)
        table = np.array([p.marker for p in prims], np.int8)
        # pid is BACKGROUND (negative) where no primitive was hit: keep it, never index with it.
        ids = np.where(lay.pid >= 0, table[np.maximum(lay.pid, 0)], np.int8(BACKGROUND))
        return ids.astype(np.int8), lay.area

    def finish(self, canvas: Image, noise: Image | None = None, gains: FloatArray | None = None) -> Image:
        """Distort a canvas into the camera image, scale it by a lighting change and add noise.

        Args:
            canvas : (H, W, 3) uint8 from :meth:`compose` (step 1).
            noise : (h, w, 3) uint8 noise biased by 8 (value 8 = no change), or None.
            gains : (3,) float on (blue, green, red) (exposure and white balance), or None.

        Returns:
            (h, w, 3) uint8 BGR.
        """
        img = cv2.remap(canvas, self.map1, self.map2, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        if gains is not None:
            img = cv2.transform(img, np.diag(np.asarray(gains, np.float64)))
        if noise is not None:
            img = cv2.subtract(cv2.add(img, noise), 8)
        return img

"""The 3D view of the avatar, drawn in software (works offscreen, no OpenGL).

The posed triangles are projected by a perspective camera in front of the
avatar, turned by :attr:`AvatarView.yaw`; faces turned away are dropped,
the rest sorted back to front (painter's algorithm) and filled flat-shaded
by a light over the viewer's shoulder with OpenCV's anti-aliased polygon
fill (a QPainter polygon per triangle costs ~50 us from Python, OpenCV's
a few), and the picture is painted with QPainter.
"""

from __future__ import annotations

from typing import Mapping

import cv2
import numpy as np
from PySide6.QtCore import QRectF, Qt
from PySide6.QtGui import QColor, QImage, QPainter, QPaintEvent
from PySide6.QtWidgets import QSizePolicy, QWidget

from ..types import FloatArray
from .avatar import Avatar

#: Light direction in view coordinates (x right, y up, z toward the viewer).
LIGHT = np.array([-0.4, 0.6, 0.7]) / np.linalg.norm([-0.4, 0.6, 0.7])
#: What the camera looks at (Unity metres) and how far it stands.
TARGET, DISTANCE = np.array([0.0, 1.22, 0.0]), 2.3
#: Height (Unity metres) and half size of the grid drawn under the seated avatar.
FLOOR_Y, FLOOR_HALF = 0.9, 0.6


def view_transform(yaw_deg: float, pitch_deg: float) -> FloatArray:
    """(3, 3) rotation from Unity coordinates to view coordinates (x right, y up, z to the viewer).

    With no yaw the viewer faces the avatar: the avatar's right (+X) is on the viewer's left.
    """
    flip = np.diag([-1.0, 1.0, 1.0])  # Unity +X (avatar's right) -> the viewer's left
    a, b = np.radians(yaw_deg), np.radians(pitch_deg)
    yaw = np.array([[np.cos(a), 0.0, np.sin(a)], [0.0, 1.0, 0.0], [-np.sin(a), 0.0, np.cos(a)]])
    pitch = np.array([[1.0, 0.0, 0.0], [0.0, np.cos(b), -np.sin(b)], [0.0, np.sin(b), np.cos(b)]])
    return pitch @ yaw @ flip


class AvatarView(QWidget):
    """Draws an :class:`Avatar` in the pose of the last bones given."""

    def __init__(self, avatar: Avatar | None = None, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.avatar = avatar or Avatar.builtin()
        self.yaw, self.pitch = 25.0, 8.0
        self.setMinimumSize(240, 240)
        self.setSizePolicy(QSizePolicy.Policy.Expanding, QSizePolicy.Policy.Expanding)
        self._bones: Mapping[str, FloatArray] = {}
        self.caption = ""
        self._background: tuple[tuple, np.ndarray] | None = None
        self.paints = 0  # paint events so far (the benchmark counts frames drawn with it)

    def set_bones(self, bones: Mapping[str, FloatArray]) -> None:
        """Pose the avatar (bone name -> (4,) quaternion, Unity, as streamed) and redraw."""
        self._bones = dict(bones)
        self.update()

    def project(self, points: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Widget pixel coordinates ``(n, 2)`` and depth ``(n,)`` (larger = nearer) of Unity points ``(n, 3)``."""
        v = (np.asarray(points, float) - TARGET) @ view_transform(self.yaw, self.pitch).T
        z = DISTANCE - v[:, 2]
        f = 0.9 * min(self.width(), self.height()) * 1.15
        x = self.width() / 2.0 + f * v[:, 0] / z
        y = self.height() / 2.0 - f * v[:, 1] / z
        return np.stack([x, y], axis=1), v[:, 2]

    def render(self, width: int, height: int) -> np.ndarray:
        """The avatar drawn into a new ``(height, width, 3) uint8`` RGB image."""
        key = (width, height, self.yaw, self.pitch)
        if self._background is None or self._background[0] != key:
            self._background = (key, self._draw_background(width, height))
        img = self._background[1].copy()
        tris, colours = [], []
        for vertices, faces, colour in self.avatar.pose(self._bones):
            tris.append(vertices[faces])
            colours.append(np.repeat([colour], len(faces), axis=0))
        t = np.concatenate(tris)  # (m, 3, 3) Unity metres
        rgb = np.concatenate(colours).astype(float)
        view = ((t.reshape(-1, 3) - TARGET) @ view_transform(self.yaw, self.pitch).T).reshape(t.shape)
        normal = np.cross(view[:, 1] - view[:, 0], view[:, 2] - view[:, 0])
        normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-12)
        xy, depth = self.project(t.reshape(-1, 3))
        xy, depth = xy.reshape(-1, 3, 2), depth.reshape(-1, 3).mean(axis=1)
        # The view flips handedness: a face turned to the viewer has its outward normal's z < 0 here.
        front = normal[:, 2] < 0.05
        shade = 0.3 + 0.7 * np.clip(-normal @ LIGHT, 0.0, 1.0)
        fill = np.clip(rgb * shade[:, None], 0, 255).astype(int)
        order = np.flatnonzero(front)[np.argsort(depth[front], kind="stable")]  # far first
        pts = np.round(xy * 16).astype(np.int32)  # 4 bits of sub-pixel precision
        for i in order:
            cv2.fillConvexPoly(img, pts[i], fill[i].tolist(), cv2.LINE_AA, 4)
        return img

    def _draw_background(self, width: int, height: int) -> np.ndarray:
        img = np.empty((height, width, 3), np.uint8)
        ramp = np.linspace(0.0, 1.0, height)[:, None]
        img[:] = (np.array([52, 58, 70]) * (1 - ramp) + np.array([24, 26, 30]) * ramp)[:, None, :].astype(np.uint8)
        y, r = FLOOR_Y, FLOOR_HALF
        for k in np.linspace(-r, r, 7):
            for line in ([[k, y, -r], [k, y, r]], [[-r, y, k], [r, y, k]]):
                a, _ = self.project(np.array(line))
                cv2.line(img, tuple(int(v) for v in a[0]), tuple(int(v) for v in a[1]), (70, 76, 90), 1, cv2.LINE_AA)
        return img

    def paintEvent(self, event: QPaintEvent) -> None:  # noqa: N802 (Qt)
        # 32-bit pixels draw as a copy (24-bit ones are converted pixel by pixel)
        self._frame = cv2.cvtColor(self.render(self.width(), self.height()), cv2.COLOR_RGB2BGRA)
        h, w = self._frame.shape[:2]
        self.paints += 1
        p = QPainter(self)
        p.drawImage(0, 0, QImage(self._frame.data, w, h, 4 * w, QImage.Format.Format_RGB32))
        if self.caption:
            p.setPen(QColor(230, 230, 230))
            p.drawText(QRectF(8, 6, self.width() - 16, 20), Qt.AlignmentFlag.AlignLeft, self.caption)
        p.end()

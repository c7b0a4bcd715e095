"""A camera view: the image, the particles and each marker's estimate.

Each marker's estimate is a disc of the marker's own colour inside a ring
coloured by its confidence (red 0 -> green 1); particles are dots of the
marker's colour. A click on the view reports the image pixel clicked.
"""

from __future__ import annotations

from typing import Mapping

import cv2
import numpy as np
from PySide6.QtCore import QPointF, QRectF, Qt, Signal
from PySide6.QtGui import QColor, QImage, QMouseEvent, QPainter, QPaintEvent, QPen
from PySide6.QtWidgets import QSizePolicy, QWidget

from ..markers import MARKERS, RGB, parse_colour
from ..types import FloatArray, Image

#: Radius of the estimate's disc and width of its confidence ring, widget pixels.
DOT_RADIUS, RING_WIDTH = 6.0, 3.0
#: Particles drawn per marker (a sample of the filter's).
PARTICLES_DRAWN = 80


def confidence_colour(confidence: float) -> QColor:
    """Red (0) through yellow to green (1)."""
    c = float(np.clip(confidence if np.isfinite(confidence) else 0.0, 0.0, 1.0))
    return QColor.fromHsvF(c / 3.0, 0.9, 0.95)


def to_qimage(image: Image) -> QImage:
    """A QImage sharing an ``(h, w, 3) uint8`` BGR array's pixels (keep the array alive).

    Raises:
        ValueError: when the array is not (h, w, 3) uint8.
    """
    if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
        raise ValueError(f"image must be (h, w, 3) uint8, got {image.shape} {image.dtype}")
    img = np.ascontiguousarray(image)
    h, w = img.shape[:2]
    return QImage(img.data, w, h, 3 * w, QImage.Format.Format_BGR888)


class CameraView(QWidget):
    """One camera's image with the tracking drawn over it.

    Signals:
        clicked(x, y): image pixel coordinates (corner origin) of a left click.
    """

    clicked = Signal(float, float)

    def __init__(self, title: str = "", parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.title = title
        self.setMinimumSize(320, 240)
        self.setSizePolicy(QSizePolicy.Policy.Expanding, QSizePolicy.Policy.Expanding)
        self._image: Image | None = None
        self._qimage: QImage | None = None
        self._points: FloatArray | None = None
        self._confidence: FloatArray | None = None
        self._particles: FloatArray | None = None
        self._colours: list[QColor] = [QColor("white")] * len(MARKERS)
        self._labels = False
        self.message = ""
        self._rng = np.random.default_rng(0)
        self._scaled: tuple[Image, Image, QImage] | None = None

    def set_colours(self, colours: Mapping[str, RGB | str]) -> None:
        """The marker colours to draw with (marker name -> sRGB)."""
        rgb = [parse_colour(colours[m], m) if isinstance(colours[m], str) else colours[m] for m in MARKERS]
        self._colours = [QColor(*c) for c in rgb]  # type: ignore[misc]

    def set_frame(
        self,
        image: Image | None,
        points: FloatArray | None = None,
        confidence: FloatArray | None = None,
        particles: FloatArray | None = None,
        labels: bool = False,
    ) -> None:
        """Show a frame.

        Args:
            image: (h, w, 3) uint8 BGR, or None for "no picture".
            points: (6, 2) float marker estimates, nan = lost.
            confidence: (6,) float in [0, 1].
            particles: (6, n, 2) float.
            labels: write each marker's name next to it.
        """
        self._image = image
        self._qimage = to_qimage(image) if image is not None else None
        self._scaled = None
        self._points = None if points is None else np.asarray(points, float)
        self._confidence = None if confidence is None else np.asarray(confidence, float)
        if particles is not None and particles.shape[1] > PARTICLES_DRAWN:
            idx = self._rng.choice(particles.shape[1], PARTICLES_DRAWN, replace=False)
            particles = particles[:, idx]
        self._particles = particles
        self._labels = labels
        self.update()

    # -- geometry -------------------------------------------------------------------

    def _frame_rect(self) -> QRectF:
        if self._qimage is None:
            return QRectF(self.rect())
        w, h = self._qimage.width(), self._qimage.height()
        s = min(self.width() / w, self.height() / h)
        return QRectF((self.width() - s * w) / 2.0, (self.height() - s * h) / 2.0, s * w, s * h)

    def to_widget(self, x: float, y: float) -> QPointF:
        """Widget coordinates of image pixel coordinates (corner origin)."""
        r = self._frame_rect()
        w = self._qimage.width() if self._qimage is not None else max(r.width(), 1.0)
        s = r.width() / w
        return QPointF(r.x() + s * x, r.y() + s * y)

    def to_image(self, point: QPointF) -> tuple[float, float] | None:
        """Image pixel coordinates of a widget point, or None outside the picture."""
        if self._qimage is None:
            return None
        r = self._frame_rect()
        if not r.contains(point):
            return None
        s = r.width() / self._qimage.width()
        return (point.x() - r.x()) / s, (point.y() - r.y()) / s

    def mousePressEvent(self, event: QMouseEvent) -> None:  # noqa: N802 (Qt)
        if event.button() == Qt.MouseButton.LeftButton:
            where = self.to_image(event.position())
            if where is not None:
                self.clicked.emit(*where)
        super().mousePressEvent(event)

    # -- drawing --------------------------------------------------------------------

    def paintEvent(self, event: QPaintEvent) -> None:  # noqa: N802 (Qt)
        p = QPainter(self)
        p.fillRect(self.rect(), QColor(24, 26, 30))
        if self._qimage is None:
            p.setPen(QColor(200, 200, 200))
            p.drawText(self.rect(), Qt.AlignmentFlag.AlignCenter, self.message or "no picture")
            p.end()
            return
        r = self._frame_rect()
        size = (max(int(round(r.width())), 1), max(int(round(r.height())), 1))
        if self._scaled is None or self._scaled[0] is not self._image or self._scaled[1].shape[1::-1] != size:
            # OpenCV scales and dots the frame in a fraction of the time QPainter takes.
            small = cv2.resize(self._image, size, interpolation=cv2.INTER_LINEAR)  # type: ignore[arg-type]
            self._dot_particles(small, size[0] / self._qimage.width())
            # 32-bit pixels are what the backing store holds: drawing them is a copy, 24-bit ones a conversion.
            bgra = cv2.cvtColor(small, cv2.COLOR_BGR2BGRA)
            self._scaled = (self._image, bgra, QImage(bgra.data, size[0], size[1], 4 * size[0],
                                                      QImage.Format.Format_RGB32))
        p.drawImage(QPointF(r.x(), r.y()), self._scaled[2])
        p.setRenderHint(QPainter.RenderHint.Antialiasing, True)
        if self._points is not None:
            conf = self._confidence if self._confidence is not None else np.ones(len(MARKERS))
            for m, (x, y) in enumerate(self._points):
                if not (np.isfinite(x) and np.isfinite(y)):
                    continue
                c = self.to_widget(float(x), float(y))
                ring = QPen(confidence_colour(conf[m]))
                ring.setWidthF(RING_WIDTH)
                p.setPen(ring)
                p.setBrush(Qt.BrushStyle.NoBrush)
                p.drawEllipse(c, DOT_RADIUS + RING_WIDTH / 2.0 + 0.5, DOT_RADIUS + RING_WIDTH / 2.0 + 0.5)
                p.setPen(Qt.PenStyle.NoPen)
                p.setBrush(self._colours[m])
                p.drawEllipse(c, DOT_RADIUS, DOT_RADIUS)
                if self._labels:  # names alternate above and below, so neighbours do not overlap
                    text = MARKERS[m].replace("_", " ")
                    width = p.fontMetrics().horizontalAdvance(text)
                    dy = -14.0 if m % 2 == 0 else 14.0 + p.fontMetrics().ascent()
                    at = c + QPointF(-width / 2.0, dy)
                    p.setPen(QColor(0, 0, 0, 200))
                    p.drawText(at + QPointF(1.0, 1.0), text)
                    p.setPen(QColor(255, 255, 255))
                    p.drawText(at, text)
        self._caption(p)
        p.end()

    def _dot_particles(self, small: Image, scale: float) -> None:
        """Draw the particles as 2x2 dots into the scaled BGR frame ``small`` (in place)."""
        if self._particles is None:
            return
        h, w = small.shape[:2]
        for m in range(min(len(self._particles), len(MARKERS))):
            pts = self._particles[m] * scale
            pts = pts[np.isfinite(pts).all(axis=1)].astype(np.intp)
            x, y = np.clip(pts[:, 0], 0, w - 2), np.clip(pts[:, 1], 0, h - 2)
            c = self._colours[m].lighter(130)
            bgr = (c.blue(), c.green(), c.red())
            for dy in (0, 1):
                for dx in (0, 1):
                    small[y + dy, x + dx] = bgr

    def _caption(self, p: QPainter) -> None:
        text = " · ".join(t for t in (self.title, self.message) if t)
        if not text:
            return
        p.setPen(Qt.PenStyle.NoPen)
        p.setBrush(QColor(0, 0, 0, 150))
        box = QRectF(6, 6, p.fontMetrics().horizontalAdvance(text) + 12, p.fontMetrics().height() + 6)
        p.drawRoundedRect(box, 4, 4)
        p.setPen(QColor(235, 235, 235))
        p.drawText(box, Qt.AlignmentFlag.AlignCenter, text)


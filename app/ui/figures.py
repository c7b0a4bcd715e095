"""Pictures of the four calibration poses: stick figures drawn with QPainter, front and side views."""

from __future__ import annotations

import numpy as np
from PySide6.QtCore import QPointF, QRectF, Qt
from PySide6.QtGui import QColor, QPainter, QPaintEvent, QPen
from PySide6.QtWidgets import QSizePolicy, QWidget

from ..calibration.poses import POSE_TARGETS
from ..markers import CHAINS, MARKERS, REFERENCE_COLOURS, parse_colour

#: Body-frame points of the head and the hips (shoulder width 100).
HEAD, HIPS = np.array([0.0, 55.0, 0.0]), np.array([0.0, -150.0, 0.0])


class PoseFigure(QWidget):
    """A stick figure holding calibration pose ``pose`` (0-3), seen from the front and, below, from its left."""

    def __init__(self, pose: int, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        if not 0 <= pose < 4:
            raise ValueError(f"pose must be 0-3, got {pose}")
        self.pose = pose
        self.setMinimumSize(300, 200)
        self.setSizePolicy(QSizePolicy.Policy.Expanding, QSizePolicy.Policy.Preferred)

    def paintEvent(self, event: QPaintEvent) -> None:  # noqa: N802 (Qt)
        p = QPainter(self)
        p.setRenderHint(QPainter.RenderHint.Antialiasing, True)
        p.fillRect(self.rect(), QColor(250, 250, 248))
        half = self.height() / 2.0
        p.setPen(QColor(120, 120, 120))
        for k, (name, side) in enumerate((("seen from the front", False), ("seen from your left", True))):
            box = QRectF(0, k * half, self.width(), half)
            self._figure(p, box, side=side)
            p.setPen(QColor(120, 120, 120))
            p.drawText(QRectF(0, box.bottom() - 22, self.width(), 18), Qt.AlignmentFlag.AlignCenter, name)
        p.end()

    def _figure(self, p: QPainter, box: QRectF, side: bool) -> None:
        pts = POSE_TARGETS[self.pose]  # (6, 3) body frame
        scale = min(box.width() / 440.0, (box.height() - 40) / 380.0)
        cx, cy = box.center().x(), box.center().y() - 12 - 20 * scale

        def to2d(v: np.ndarray) -> QPointF:
            # front: the performer faces us, their left (+X) on our right; side: seen from their left, facing left
            h = -v[2] if side else v[0]
            return QPointF(cx + scale * h, cy - scale * v[1])

        ink = QPen(QColor(60, 60, 70), max(2.0, 6 * scale))
        ink.setCapStyle(Qt.PenCapStyle.RoundCap)
        p.setPen(ink)
        neck = np.zeros(3)
        p.drawLine(to2d(neck), to2d(HIPS))
        if not side:
            p.drawLine(to2d(pts[MARKERS.index("right_shoulder")]), to2d(pts[MARKERS.index("left_shoulder")]))
        p.setBrush(QColor(250, 250, 248))
        p.drawEllipse(to2d(HEAD), 30 * scale, 34 * scale)
        order = CHAINS if not side else CHAINS[::-1]  # side view: the near (left) arm last, on top
        for shoulder, elbow, hand in order:
            arm = QPen(QColor(60, 60, 70) if not side or shoulder == MARKERS.index("left_shoulder")
                       else QColor(150, 150, 160), max(2.0, 6 * scale))
            arm.setCapStyle(Qt.PenCapStyle.RoundCap)
            p.setPen(arm)
            p.drawLine(to2d(pts[shoulder]), to2d(pts[elbow]))
            p.drawLine(to2d(pts[elbow]), to2d(pts[hand]))
            for m in (shoulder, elbow, hand):
                p.setPen(Qt.PenStyle.NoPen)
                p.setBrush(QColor(*parse_colour(REFERENCE_COLOURS[MARKERS[m]])))
                p.drawEllipse(to2d(pts[m]), 9 * scale + 2, 9 * scale + 2)

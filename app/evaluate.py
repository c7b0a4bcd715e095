"""Errors of a processed session against the simulator's ground truth.

Used by the end-to-end tests and the benchmarks; pure numpy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .markers import CHAINS, MARKERS
from .types import BoolArray, FloatArray, check_shape


def angle_between(a: FloatArray, b: FloatArray) -> FloatArray:
    """Angles in degrees between vectors ``a`` and ``b`` ``(..., 3)``; nan where either is nan or zero."""
    na = np.linalg.norm(a, axis=-1)
    nb = np.linalg.norm(b, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        cos = np.sum(a * b, axis=-1) / (na * nb)
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


def segments(points: FloatArray) -> FloatArray:
    """Arm segment vectors of markers ``(..., 6, 3)``: ``(..., 4, 3)``.

    Order: right upper arm, right forearm, left upper arm, left forearm.
    """
    out = []
    for shoulder, elbow, hand in CHAINS:
        out.append(points[..., elbow, :] - points[..., shoulder, :])
        out.append(points[..., hand, :] - points[..., elbow, :])
    return np.stack(out, axis=-2)


def elbow_angles(points: FloatArray) -> FloatArray:
    """Elbow angles in degrees of markers ``(..., 6, 3)``: ``(..., 2)``, right then left; 180 = straight.

    The angle between the vectors elbow->shoulder and elbow->hand (the method
    paper's section 6.2 check: 90 degrees for a right angle, 180 for a
    straight arm).
    """
    seg = segments(points)
    return np.stack([180.0 - angle_between(seg[..., 0, :], seg[..., 1, :]),
                     180.0 - angle_between(seg[..., 2, :], seg[..., 3, :])], axis=-1)


@dataclass
class TrackingErrors:
    """2D errors per camera and marker over the frames where the truth is visible."""

    errors: FloatArray  # (n, c, 6) px, inf where the estimate is missing, nan where not visible
    visible: BoolArray  # (n, c, 6)

    def within(self, px: float = 15.0) -> FloatArray:
        """Fraction of visible frames within ``px`` of the truth, ``(c, 6)``."""
        ok = (self.errors <= px) & self.visible
        return ok.sum(axis=0) / np.maximum(self.visible.sum(axis=0), 1)

    def worst_within(self, px: float = 15.0) -> tuple[float, str]:
        """The worst marker's fraction within ``px`` and its name (``"left:right_hand"``)."""
        frac = self.within(px)
        c, m = np.unravel_index(np.argmin(frac), frac.shape)
        return float(frac[c, m]), f"{('left', 'right')[c]}:{MARKERS[m]}"


def tracking_errors(image: FloatArray, truth_image: FloatArray, visible: BoolArray) -> TrackingErrors:
    """Compare tracked pixel positions with the truth.

    Args:
        image : (n, c, 6, 2) float, tracked positions, nan where lost.
        truth_image : (n, c, 6, 2) float.
        visible : (n, c, 6) bool.
    """
    check_shape(image, (None, None, len(MARKERS), 2), "image")
    err = np.linalg.norm(image - truth_image, axis=-1)
    err = np.where(np.isnan(err), np.inf, err)
    err = np.where(visible, err, np.nan)
    return TrackingErrors(errors=err, visible=np.asarray(visible, bool))


@dataclass
class PoseErrors:
    """3D arm errors per frame."""

    direction: FloatArray  # (n, 4) degrees: R upper, R fore, L upper, L fore
    elbow: FloatArray  # (n, 2) degrees: right, left

    def summary(self) -> dict[str, float]:
        """Median and 95th percentile of the direction errors, median elbow error (nan-aware)."""
        d = self.direction[np.isfinite(self.direction)]
        e = self.elbow[np.isfinite(self.elbow)]
        return {
            "direction_median": float(np.median(d)) if d.size else float("nan"),
            "direction_p95": float(np.percentile(d, 95)) if d.size else float("nan"),
            "elbow_median": float(np.median(e)) if e.size else float("nan"),
            "missing": float(1.0 - d.size / max(self.direction.size, 1)),
        }


def pose_errors(position: FloatArray, truth: FloatArray) -> PoseErrors:
    """Arm direction and elbow-angle errors of body-frame markers ``(n, 6, 3)`` against the truth."""
    check_shape(position, (None, len(MARKERS), 3), "position")
    return PoseErrors(
        direction=angle_between(segments(position), segments(truth)),
        elbow=np.abs(elbow_angles(position) - elbow_angles(truth)),
    )

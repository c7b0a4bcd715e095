"""What the calibration wizard decides, without Qt: holding still, which pose, colours, the result check.

- :func:`held_still`: the markers moved less than a threshold for about a second;
- :func:`classify_pose`: which of the four calibration poses (interface page)
  the markers show, judged in the image against the performer's own T-pose;
- :func:`sample_colour`, :func:`learn_colours`: marker colours from clicks or the T-pose;
- :func:`pose_track`: captured windows laid end to end for
  :func:`armcap.calibration.poses.average_pose_points`;
- :func:`check_calibration`: elbow angles of the poses rebuilt in 3D, in the
  spirit of the method paper's sec. 6.2 check (straight arms 180 degrees,
  bent elbows 90), and plain advice when a camera or the light is poor.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np
import numpy.typing as npt

from ..calibration.file import Calibration
from ..calibration.triangulate import triangulate
from ..calibration.wand import fix_swaps
from ..markers import MARKERS, RGB
from ..solve import elbow_angle
from ..types import FloatArray, Image

#: A hold: no marker further than this from its median position (pixels) ...
STILL_PX = 6.0
#: ... for this long (seconds).
STILL_SECONDS = 1.0
#: ... in this fraction of the hold's frames, for each marker.
STEADY_FRACTION = 0.8
#: The elbow angle (degrees) of each pose, 180 = straight.
POSE_ANGLES = np.array([180.0, 180.0, 180.0, 90.0])
#: Names and how-to of the four poses (interface page).
POSES: tuple[tuple[str, str], ...] = (
    ("T-pose", "both arms straight out to the sides, level with the shoulders"),
    ("Arms forward", "both arms straight forward, level and parallel, pointing at the cameras"),
    ("Arms up", "both arms straight up, parallel"),
    ("Elbows in", "upper arms hanging at your sides, elbows bent square, forearms pointing forward"),
)
#: A pose matches when its markers lie this close (body units, shoulder width 100) on average.
POSE_MATCH = 35.0
#: Reprojection RMS (pixels) above which a camera is called poor.
POOR_RMS = 4.0
#: Elbow angle error (degrees) above which the check is called poor.
POOR_ANGLE = 15.0
_HANDS = [MARKERS.index("right_hand"), MARKERS.index("left_hand")]


def held_still(points: npt.ArrayLike, fps: float, seconds: float = STILL_SECONDS,
               threshold: float = STILL_PX, steady: float = STEADY_FRACTION) -> bool:
    """Whether the tracked markers held still for the last ``seconds``.

    A marker the arms hide now and then (a shoulder behind a forearm pointing
    at the camera) gives a few stray estimates; it counts as still when most
    of its frames are.

    Args:
        points: (k, c, 6, 2) float, the most recent tracked frames (oldest first), nan = lost.
        fps: the frame rate.
        seconds: how long the hold must last.
        threshold: distance (pixels) from a marker's median position that counts as moving.
        steady: fraction of the frames each seen marker must stay within ``threshold``.

    Returns:
        True when the last ``round(fps * seconds)`` frames all see both hands in
        every camera and every marker seen in most of them stays put in ``steady`` of them.
    """
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 4 or p.shape[2:] != (len(MARKERS), 2):
        raise ValueError(f"points must have shape (k, c, 6, 2), got {p.shape}")
    n = max(2, int(round(fps * seconds)))
    if len(p) < n:
        return False
    w = p[-n:]
    if not np.isfinite(w[:, :, _HANDS]).all():
        return False
    seen = np.isfinite(w[..., 0])  # (n, c, 6)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # markers never seen: all-nan medians
        med = np.nanmedian(w, axis=0)
    dev = np.linalg.norm(w - med, axis=-1)
    within = (dev <= threshold).sum(axis=0) / np.maximum(seen.sum(axis=0), 1)  # (c, 6)
    counted = seen.mean(axis=0) >= 0.5
    return bool(np.all(within[counted] >= steady))


def _axes(tpose: FloatArray) -> tuple[FloatArray, FloatArray, float, FloatArray]:
    """Image origin (shoulder midpoint), unit X (to the left shoulder), unit up, and px per body unit."""
    rs, ls = tpose[MARKERS.index("right_shoulder")], tpose[MARKERS.index("left_shoulder")]
    x = ls - rs
    scale = float(np.linalg.norm(x)) / 100.0
    ux = x / max(np.linalg.norm(x), 1e-9)
    up = np.array([ux[1], -ux[0]])  # image y points down: up is X turned a quarter anticlockwise
    if up[1] > 0:
        up = -up
    return (rs + ls) / 2.0, ux, scale, up


def _labellings(shared: Sequence[tuple[int, int]]) -> list[npt.NDArray[np.intp]]:
    """(6,) marker orders: every choice of which shared-colour pairs are traded."""
    out = [np.arange(len(MARKERS))]
    for i, j in shared:
        for order in list(out):
            traded = order.copy()
            traded[[i, j]] = traded[[j, i]]
            out.append(traded)
    return out


def classify_pose(points: npt.ArrayLike, tpose: npt.ArrayLike,
                  shared: Sequence[tuple[int, int]] = ()) -> int | None:
    """Which calibration pose (0-3) the markers show, or None when unsure.

    Each pose's targets (interface page) are drawn with the performer's own
    T-pose image axes (weak perspective: body X along the shoulders, Y up,
    Z ignored) and the nearest one wins, per camera; the cameras must agree.
    Markers that share a colour may have traded places on the way into the
    pose (the wizard tracks without the 3D checks): each camera is matched
    with either labelling of each such pair (the calibration sorts them out
    the same way, :func:`armcap.calibration.poses.calibrate_poses`).

    Args:
        points: (c, 6, 2) float, the held marker positions, nan = unseen.
        tpose: (c, 6, 2) float, the same camera's markers in the T-pose.
        shared: marker index pairs that share a colour.
    """
    from ..calibration.poses import POSE_TARGETS
    p, t = np.asarray(points, float), np.asarray(tpose, float)
    if p.shape != t.shape or p.ndim != 3 or p.shape[1:] != (len(MARKERS), 2):
        raise ValueError(f"points and tpose must both have shape (c, 6, 2), got {p.shape} and {t.shape}")
    votes = []
    for c in range(len(p)):
        if not np.isfinite(t[c]).all():
            continue
        origin, ux, scale, up = _axes(t[c])
        seen = np.isfinite(p[c]).all(axis=1)
        if seen.sum() < 4:
            continue
        # body X is toward the performer's left; in a camera facing them that is image +x (the T-pose order)
        predicted = origin + scale * (POSE_TARGETS[..., 0:1] * ux + POSE_TARGETS[..., 1:2] * up)  # (4, 6, 2)
        cost = np.min([np.linalg.norm(predicted[:, seen[order]] - p[c][order][seen[order]], axis=-1).mean(axis=1)
                       for order in _labellings(shared)], axis=0)  # (4,)
        best = int(np.argmin(cost))
        if cost[best] > POSE_MATCH * scale:
            return None
        votes.append(best)
    if not votes or len(set(votes)) != 1:
        return None
    return votes[0]


def sample_colour(image: Image, x: float, y: float, radius: int = 3) -> RGB:
    """The median sRGB colour of a square of side ``2 radius + 1`` around pixel (x, y) (corner origin).

    Raises:
        ValueError: when (x, y) is outside the image.
    """
    h, w = image.shape[:2]
    cx, cy = int(np.floor(x)), int(np.floor(y))
    if not (0 <= cx < w and 0 <= cy < h):
        raise ValueError(f"({x:.0f}, {y:.0f}) is outside the {w}x{h} image")
    patch = image[max(0, cy - radius):cy + radius + 1, max(0, cx - radius):cx + radius + 1].reshape(-1, 3)
    b, g, r = np.median(patch, axis=0)
    return int(round(r)), int(round(g)), int(round(b))


def learn_colours(images: Sequence[Image], points: npt.ArrayLike, radius: int = 3) -> dict[str, RGB]:
    """All six colours at the markers found in T-pose images (both cameras; same-colour pairs averaged).

    Args:
        images: one BGR image per camera.
        points: (c, 6, 2) float marker positions in those images, nan = not found.

    Raises:
        ValueError: when a marker is found in no camera.
    """
    pts = np.asarray(points, float)
    out: dict[str, RGB] = {}
    for m, name in enumerate(MARKERS):
        samples = [sample_colour(img, *pts[c, m], radius=radius) for c, img in enumerate(images)
                   if np.isfinite(pts[c, m]).all()]
        if not samples:
            raise ValueError(f"{name} was not found in any camera")
        out[name] = tuple(int(v) for v in np.median(np.array(samples), axis=0))  # type: ignore[assignment]
    return out


def pose_track(windows: Sequence[tuple[FloatArray, FloatArray]]) -> tuple[FloatArray, FloatArray, list[int]]:
    """Four captured windows end to end, with the frame at the middle of each.

    Args:
        windows: per pose ``(points (k, c, 6, 2), confidence (k, c, 6))``.

    Returns:
        track (n, c, 6, 2), confidence (n, c, 6), pose frames (4,), for
        :func:`armcap.calibration.poses.average_pose_points`.
    """
    if len(windows) != 4:
        raise ValueError(f"need the four poses' windows, got {len(windows)}")
    frames, start = [], 0
    for pts, _ in windows:
        frames.append(start + len(pts) // 2)
        start += len(pts)
    return (np.concatenate([w[0] for w in windows]), np.concatenate([w[1] for w in windows]), frames)


@dataclass
class CalibrationCheck:
    """How good a calibration is, in plain words.

    Attributes:
        rms: (c,) reprojection RMS per camera, pixels.
        angles: (4, 2) elbow angle per pose (right, left arm), degrees, nan where not rebuilt.
        angle_error: mean |angle - ideal| over the rebuilt ones, degrees.
        advice: sentences for the user (empty when all is well).
    """

    rms: FloatArray
    angles: FloatArray
    angle_error: float
    advice: list[str] = field(default_factory=list)

    @property
    def good(self) -> bool:
        return not self.advice


def check_calibration(calib: Calibration, image_points: npt.ArrayLike,
                      shared: Sequence[tuple[int, int]] = ()) -> CalibrationCheck:
    """Rebuild the four poses in 3D and compare the elbow angles with the poses' (paper sec. 6.2).

    Args:
        calib: the calibration just made.
        image_points: (4, c, 6, 2) float, the poses' marker images it was made from.
        shared: marker index pairs that share a colour: where they traded places
            in a pose, they are put back first (:func:`armcap.calibration.wand.fix_swaps`).
    """
    img = np.asarray(image_points, float)
    if img.ndim != 4 or img.shape[0] != 4 or img.shape[2:] != (len(MARKERS), 2):
        raise ValueError(f"image_points must have shape (4, c, 6, 2), got {img.shape}")
    c = img.shape[1]
    img = img.copy()
    for m in (MARKERS.index("right_shoulder"), MARKERS.index("left_shoulder")):
        # a shoulder stays put in every pose: where an arm hides it in one, take it from the others
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            still = np.nanmedian(img[:, :, m], axis=0)  # (c, 2)
        img[:, :, m] = np.where(np.isfinite(img[:, :, m]), img[:, :, m], still[None])
    if c == 2:
        img = fix_swaps(calib.params, img, shared)
    flat = img.transpose(1, 0, 2, 3).reshape(c, 4 * len(MARKERS), 2)
    x, _, _ = triangulate(calib.params, flat)
    angles = elbow_angle(x.reshape(4, len(MARKERS), 3))  # (4, 2)
    err = np.abs(angles - POSE_ANGLES[:, None])
    angle_error = float(np.nanmean(err)) if np.isfinite(err).any() else float("nan")
    rms = np.array([cam.rms_px for cam in calib.cameras])
    advice = []
    for k, (name, r) in enumerate(zip(("left", "right"), rms)):
        if r > POOR_RMS:
            advice.append(f"The {name} camera fits poorly ({r:.1f} px): check that it sees both arms whole in "
                          "every pose, and move it a little to the side so the arms do not point straight at it.")
    if not np.isfinite(angle_error):
        advice.append("No pose could be rebuilt in 3D: both cameras must see the arms in every pose.")
    elif angle_error > POOR_ANGLE:
        advice.append(f"Rebuilt elbows are off by {angle_error:.0f} degrees on average: hold the poses straighter, "
                      "put the cameras further apart, or light the markers better (no strong light behind you).")
    seen = np.isfinite(img).all(axis=-1).sum(axis=(0, 2))  # per camera
    for name, n in zip(("left", "right"), seen):
        if n < 16:
            advice.append(f"The {name} camera lost markers in some poses ({n} of 24 seen): better, even light helps.")
    return CalibrationCheck(rms=rms, angles=angles, angle_error=angle_error, advice=advice)


__all__ = ["CalibrationCheck", "POSES", "check_calibration", "classify_pose", "held_position", "held_still",
           "learn_colours", "pose_track", "sample_colour"]


def held_position(points: npt.ArrayLike) -> FloatArray:
    """The median position ``(c, 6, 2)`` of each marker over frames ``(k, c, 6, 2)``; nan where never seen."""
    p = np.asarray(points, dtype=np.float64)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return np.nanmedian(p, axis=0)

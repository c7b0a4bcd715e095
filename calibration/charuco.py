"""Intrinsics from a ChArUco board (opencv-contrib's aruco module), kept per camera.

Optional: a board shown on a phone screen or printed, held in front of one
webcam at a few angles, gives that camera's focal length, principal point
and radial distortion once; the file is reused by every later calibration
of that camera (``armcap calibrate --intrinsics LEFT,RIGHT``), so the
motion refinement only has to find the poses.

Intrinsics file (JSON)::

    {"format": "armcap-intrinsics", "version": 1, "size": [640, 480],
     "K": [[f, 0, cx], [0, f, cy], [0, 0, 1]], "dist": [k1, k2],
     "rms_px": 0.3, "views": 14, "created": "..."}

with armcap's corner-origin pixels (OpenCV's ``cx, cy`` + 0.5).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from typing import Iterable, Sequence

import cv2
import numpy as np

from armcap.files import atomic_write, read_json
from armcap.types import FloatArray, Image

from .camera import Camera
from .dlt import CalibrationError
from .file import now_iso

FORMAT = "armcap-intrinsics"
#: Fewest ChArUco corners a view must show to be used.
MIN_CORNERS = 8
#: Fewest views a calibration needs.
MIN_VIEWS = 3


@dataclass(frozen=True)
class BoardSpec:
    """A ChArUco board: squares across and down, square and marker side (any unit), ArUco dictionary name."""

    squares: tuple[int, int] = (7, 5)
    square: float = 0.04
    marker: float = 0.03
    dictionary: str = "DICT_4X4_50"

    def board(self) -> "cv2.aruco.CharucoBoard":
        """The OpenCV board.

        Raises:
            CalibrationError: for an unknown dictionary or impossible sizes.
        """
        if not hasattr(cv2.aruco, self.dictionary):
            raise CalibrationError(f"unknown ArUco dictionary {self.dictionary!r} (e.g. DICT_4X4_50)")
        if not 0 < self.marker < self.square or min(self.squares) < 2:
            raise CalibrationError("a ChArUco board needs 2x2 or more squares and markers smaller than the squares")
        dictionary = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, self.dictionary))
        return cv2.aruco.CharucoBoard(self.squares, self.square, self.marker, dictionary)


@dataclass(frozen=True)
class Intrinsics:
    """One camera's intrinsics from a board (corner-origin pixels).

    Attributes:
        f, cx, cy, k1, k2: as in :class:`.camera.Camera`.
        size: (w, h) of the images.
        rms_px: the board calibration's RMS reprojection error.
        views: how many views it used.
    """

    f: float
    cx: float
    cy: float
    k1: float
    k2: float
    size: tuple[int, int]
    rms_px: float
    views: int

    def camera(self) -> Camera:
        """A :class:`.camera.Camera` with these intrinsics (identity pose)."""
        return Camera(self.f, self.cx, self.cy, self.k1, self.k2, np.eye(3), np.array([0.0, 0.0, 1.0]))


def detect(images: Iterable[Image], spec: BoardSpec = BoardSpec()) -> tuple[list[FloatArray], list[FloatArray], tuple[int, int]]:
    """The board's corners in every image that shows enough of it.

    Args:
        images: BGR or grey images of one camera.
        spec: the board.

    Returns:
        object points (k_i, 3) and image points (k_i, 2) per usable view
        (OpenCV pixels, centres at integers), and the image size.
    """
    board = spec.board()
    detector = cv2.aruco.CharucoDetector(board)
    objects, points = [], []
    size = (0, 0)
    for img in images:
        grey = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY) if img.ndim == 3 else img
        size = (grey.shape[1], grey.shape[0])
        corners, ids, _, _ = detector.detectBoard(grey)
        if corners is None or ids is None or len(corners) < MIN_CORNERS:
            continue
        obj, pts = board.matchImagePoints(corners, ids)
        if obj is None or len(obj) < MIN_CORNERS:
            continue
        objects.append(obj.reshape(-1, 3).astype(np.float32))
        points.append(pts.reshape(-1, 2).astype(np.float32))
    return objects, points, size


def calibrate_board(images: Iterable[Image], spec: BoardSpec = BoardSpec(), radial: int = 2) -> Intrinsics:
    """Calibrate one camera's intrinsics from views of a ChArUco board.

    Square pixels (fixed aspect ratio 1), no tangential distortion, ``radial``
    radial terms (1 or 2).

    Raises:
        CalibrationError: when fewer than :data:`MIN_VIEWS` views show the board.
    """
    objects, points, size = detect(images, spec)
    if len(objects) < MIN_VIEWS:
        raise CalibrationError(f"the board was found in {len(objects)} views, {MIN_VIEWS} or more at different "
                               "angles are needed")
    w, h = size
    k0 = np.array([[0.8 * w, 0.0, (w - 1) / 2.0], [0.0, 0.8 * w, (h - 1) / 2.0], [0.0, 0.0, 1.0]])
    flags = (cv2.CALIB_USE_INTRINSIC_GUESS | cv2.CALIB_FIX_ASPECT_RATIO | cv2.CALIB_ZERO_TANGENT_DIST
             | cv2.CALIB_FIX_K3 | (cv2.CALIB_FIX_K2 if radial < 2 else 0))
    rms, k, dist, _, _ = cv2.calibrateCamera(objects, points, size, k0, np.zeros(5), flags=flags)
    dist = np.asarray(dist).ravel()
    return Intrinsics(float(k[0, 0]), float(k[0, 2]) + 0.5, float(k[1, 2]) + 0.5, float(dist[0]), float(dist[1]),
                      (int(w), int(h)), float(rms), len(objects))


def save_intrinsics(path: str | os.PathLike[str], intr: Intrinsics) -> None:
    """Write an intrinsics file atomically."""
    data = {"format": FORMAT, "version": 1, "size": list(intr.size),
            "K": [[intr.f, 0.0, intr.cx], [0.0, intr.f, intr.cy], [0.0, 0.0, 1.0]], "dist": [intr.k1, intr.k2],
            "rms_px": intr.rms_px, "views": intr.views, "created": now_iso()}
    with atomic_write(path) as fh:
        json.dump(data, fh, indent=2)
        fh.write("\n")


def load_intrinsics(path: str | os.PathLike[str]) -> Camera:
    """Read an intrinsics file as a :class:`.camera.Camera` (identity pose).

    Raises:
        CalibrationError: one line for a missing, unreadable or malformed file.
    """
    where = f"intrinsics file {os.fspath(path)!r}"
    data = read_json(path, "intrinsics file", CalibrationError)
    if not isinstance(data, dict) or data.get("format") != FORMAT or data.get("version") != 1:
        raise CalibrationError(f"{where} is not an armcap intrinsics file (version 1)")
    try:
        k = np.array(data["K"], dtype=np.float64)
        dist = np.array(data["dist"], dtype=np.float64)
        if k.shape != (3, 3) or dist.shape != (2,):
            raise ValueError("shape")
        return Camera(k[0, 0], k[0, 2], k[1, 2], dist[0], dist[1], np.eye(3), np.array([0.0, 0.0, 1.0]))
    except (KeyError, TypeError, ValueError):
        raise CalibrationError(f"{where}: \"K\" must be a 3x3 matrix and \"dist\" [k1, k2]") from None


def read_frames(video: str, every: int = 10, limit: int = 60) -> Sequence[Image]:
    """Every ``every``-th frame of a video, at most ``limit`` of them.

    Raises:
        CalibrationError: when the video cannot be read.
    """
    cap = cv2.VideoCapture(video)
    if not cap.isOpened():
        raise CalibrationError(f"cannot read the video {video!r}")
    frames = []
    i = 0
    try:
        while len(frames) < limit:
            ok, img = cap.read()
            if not ok:
                break
            if i % every == 0:
                frames.append(img)
            i += 1
    finally:
        cap.release()
    if not frames:
        raise CalibrationError(f"the video {video!r} has no frames")
    return frames

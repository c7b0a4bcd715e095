"""The calibration file: versioned JSON holding each camera's DLT parameters.

Version 1::

    {"format": "armcap-calibration", "version": 1,
     "method": "poses-dlt", "created": "2024-05-01T12:00:00+00:00",
     "cameras": [{"name": "left", "size": [640, 480],
                  "dlt": [p1, ..., p11], "rms_px": 0.8, "n_points": 18},
                 {"name": "right", ...}]}

Cameras are in camera index order (0 = ``--left``, 1 = ``--right``). The
DLT parameters are the 11 of eqs. 6-7 for corner-origin pixel coordinates
(docs/design.md) and body-frame 3D coordinates.

Room to grow: the reader dispatches on ``version`` through
:data:`_CAMERA_READERS`, one function per version turning a camera object into
a :class:`CameraCalibration`. A richer camera model (focal length, principal
point, distortion, pose) becomes version 2 by adding optional fields to
:class:`CameraCalibration` (defaulting to ``None``), a version-2 camera
reader that fills them, and a writer that emits them; version-1 files keep
loading, and ``dlt`` stays present so that triangulation needs no change.
"""

from __future__ import annotations

import datetime as _dt
import json
import math
import os
from dataclasses import dataclass
from typing import Any, Callable, Sequence

import numpy as np
import numpy.typing as npt

from armcap.files import atomic_write, read_json
from armcap.types import FloatArray

from .dlt import CalibrationError, decompose

FORMAT = "armcap-calibration"
#: The version this module writes.
VERSION = 1
#: Names of cameras 0 and 1 (the ``--left`` and ``--right`` videos).
CAMERA_NAMES: tuple[str, ...] = ("left", "right")


def camera_name(index: int) -> str:
    """``"left"``, ``"right"``, then ``"camera3"``, ... for camera ``index`` (0-based)."""
    return CAMERA_NAMES[index] if index < len(CAMERA_NAMES) else f"camera{index + 1}"


def now_iso() -> str:
    """The current UTC time as ISO 8601 with seconds, for ``Calibration.created``."""
    return _dt.datetime.now(_dt.timezone.utc).replace(microsecond=0).isoformat()


@dataclass(eq=False)
class CameraCalibration:
    """One camera's calibration.

    Attributes:
        dlt: (11,) float, p1..p11 of eqs. 6-7.
        size: (w, h) of the camera's images in pixels.
        rms_px: RMS reprojection error of the calibration points, pixels.
        n_points: how many distinct calibration points the DLT used.
        rejected: how many seen points were left out as outliers (a marker
            tracked onto the wrong spot at a pose).

    Raises:
        ValueError: (on construction) for a wrong-length or non-finite
            ``dlt``, a non-positive size, a negative or non-finite error.
    """

    dlt: FloatArray
    size: tuple[int, int]
    rms_px: float
    n_points: int
    rejected: int = 0

    def __post_init__(self) -> None:
        self.dlt = np.array(self.dlt, dtype=np.float64)
        if self.dlt.shape != (11,) or not np.isfinite(self.dlt).all():
            raise ValueError(f"dlt must be 11 finite numbers, got shape {self.dlt.shape}")
        if len(self.size) != 2 or any(int(v) != v or v <= 0 for v in self.size):
            raise ValueError(f"size must be two positive integers (w, h), got {self.size!r}")
        self.size = (int(self.size[0]), int(self.size[1]))
        self.rms_px = float(self.rms_px)
        if not (math.isfinite(self.rms_px) and self.rms_px >= 0.0):
            raise ValueError(f"rms_px must be a finite non-negative number, got {self.rms_px}")
        if int(self.n_points) != self.n_points or self.n_points < 0:
            raise ValueError(f"n_points must be a non-negative integer, got {self.n_points!r}")
        self.n_points = int(self.n_points)
        if int(self.rejected) != self.rejected or self.rejected < 0:
            raise ValueError(f"rejected must be a non-negative integer, got {self.rejected!r}")
        self.rejected = int(self.rejected)


@dataclass(eq=False)
class Calibration:
    """All cameras' calibration, in camera index order.

    Attributes:
        cameras: one :class:`CameraCalibration` per camera (2 or more).
        created: when it was made, ISO 8601 (:func:`now_iso`).
        method: how it was made; ``"poses-dlt"`` = the four held poses and
            a DLT per camera (paper sec. 4.1).
    """

    cameras: list[CameraCalibration]
    created: str
    method: str = "poses-dlt"

    @property
    def params(self) -> FloatArray:
        """(c, 11) float: the DLT parameters of every camera, for triangulation."""
        return np.stack([cam.dlt for cam in self.cameras])

    @property
    def sizes(self) -> list[tuple[int, int]]:
        """The (w, h) of every camera."""
        return [cam.size for cam in self.cameras]

    def summary(self) -> str:
        """One line per camera: name, points, RMS error, focal length."""
        lines = []
        for i, cam in enumerate(self.cameras):
            try:
                k, _, _ = decompose(cam.dlt)
                focal = f", focal {k[0, 0]:.0f}x{k[1, 1]:.0f} px"
            except CalibrationError:
                focal = ""
            lines.append(f"{camera_name(i)} camera: {cam.n_points} points, rms {cam.rms_px:.2f} px{focal}")
        return "\n".join(lines)


def calibration_to_dict(calib: Calibration) -> dict[str, Any]:
    """The version-1 JSON object of a calibration."""
    return {
        "format": FORMAT,
        "version": VERSION,
        "method": calib.method,
        "created": calib.created,
        "cameras": [
            {
                "name": camera_name(i),
                "size": [cam.size[0], cam.size[1]],
                "dlt": [float(v) for v in cam.dlt],
                "rms_px": cam.rms_px,
                "n_points": cam.n_points,
                "rejected_points": cam.rejected,
            }
            for i, cam in enumerate(calib.cameras)
        ],
    }


def save_calibration(path: str | os.PathLike[str], calib: Calibration) -> None:
    """Write a calibration file atomically (no partial file on failure).

    Args:
        path: the output file.
        calib: 2 or more cameras.

    Raises:
        ValueError: for fewer than two cameras.
        OSError: when the file cannot be written.
    """
    if len(calib.cameras) < 2:
        raise ValueError(f"a calibration needs 2 or more cameras, got {len(calib.cameras)}")
    data = calibration_to_dict(calib)
    with atomic_write(path) as fh:
        json.dump(data, fh, indent=2, allow_nan=False)
        fh.write("\n")


def _is_int(v: object) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_number(v: object) -> bool:
    return (_is_int(v) or isinstance(v, float)) and math.isfinite(v)  # type: ignore[arg-type]


def _camera_v1(obj: object, where: str) -> CameraCalibration:
    """Read one version-1 camera object.

    Raises:
        CalibrationError: naming ``where`` and the bad field.
    """
    if not isinstance(obj, dict):
        raise CalibrationError(f"{where} is not a JSON object")
    for key in ("size", "dlt", "rms_px", "n_points"):
        if key not in obj:
            raise CalibrationError(f"{where} lacks \"{key}\"")
    if "name" in obj and not isinstance(obj["name"], str):
        raise CalibrationError(f"{where}: \"name\" must be a string")
    size, dlt = obj["size"], obj["dlt"]
    if not (isinstance(size, list) and len(size) == 2 and all(_is_int(v) and v > 0 for v in size)):
        raise CalibrationError(f"{where}: \"size\" must be [width, height] in pixels, got {size!r}")
    if not (isinstance(dlt, list) and len(dlt) == 11 and all(_is_number(v) for v in dlt)):
        got = f"{len(dlt)} values" if isinstance(dlt, list) else repr(dlt)
        raise CalibrationError(f"{where}: \"dlt\" must be 11 finite numbers, got {got}")
    if not (_is_number(obj["rms_px"]) and obj["rms_px"] >= 0):
        raise CalibrationError(f"{where}: \"rms_px\" must be a non-negative number")
    if not (_is_int(obj["n_points"]) and obj["n_points"] >= 0):
        raise CalibrationError(f"{where}: \"n_points\" must be a non-negative integer")
    rejected = obj.get("rejected_points", 0)
    if not (_is_int(rejected) and rejected >= 0):
        raise CalibrationError(f"{where}: \"rejected_points\" must be a non-negative integer")
    return CameraCalibration(
        dlt=np.array(dlt, dtype=np.float64),
        size=(size[0], size[1]),
        rms_px=float(obj["rms_px"]),
        n_points=obj["n_points"],
        rejected=rejected,
    )


#: Camera reader of each version this module reads.
_CAMERA_READERS: dict[int, Callable[[object, str], CameraCalibration]] = {1: _camera_v1}


def calibration_from_dict(data: object, source: str = "calibration") -> Calibration:
    """Check a decoded calibration object and build the :class:`Calibration`.

    Args:
        data: the decoded JSON.
        source: how messages name the file.

    Raises:
        CalibrationError: one line naming the first problem.
    """
    if not isinstance(data, dict):
        raise CalibrationError(f"{source} is not a JSON object")
    if data.get("format") != FORMAT:
        raise CalibrationError(f"{source} is not an armcap calibration (format {data.get('format')!r})")
    version = data.get("version")
    if not _is_int(version) or version not in _CAMERA_READERS:
        known = ", ".join(str(v) for v in sorted(_CAMERA_READERS))
        raise CalibrationError(f"{source} has version {version!r}; this armcap reads version {known}")
    for key in ("method", "created"):
        if not isinstance(data.get(key), str):
            raise CalibrationError(f"{source}: \"{key}\" must be a string")
    cameras = data.get("cameras")
    if not isinstance(cameras, list):
        raise CalibrationError(f"{source}: \"cameras\" must be a list")
    if len(cameras) < 2:
        raise CalibrationError(f"{source} holds {len(cameras)} camera(s), 2 or more are needed")
    reader = _CAMERA_READERS[version]
    cams = [reader(obj, f"{source}: camera {i + 1}") for i, obj in enumerate(cameras)]
    return Calibration(cameras=cams, created=data["created"], method=data["method"])


def load_calibration(path: str | os.PathLike[str]) -> Calibration:
    """Read a calibration file.

    Raises:
        CalibrationError: one clear line for a missing or unreadable file,
            bad JSON, a wrong format or version, or wrong field lengths.
    """
    source = f"calibration file {os.fspath(path)!r}"
    data = read_json(path, "calibration file", CalibrationError)
    return calibration_from_dict(data, source)


def make_calibration(
    params: npt.ArrayLike,
    sizes: Sequence[tuple[int, int]],
    rms_px: Sequence[float],
    n_points: Sequence[int],
    method: str = "poses-dlt",
) -> Calibration:
    """Build a :class:`Calibration` from per-camera arrays, stamped now.

    Args:
        params: (c, 11) float DLT parameters.
        sizes, rms_px, n_points: one entry per camera.
        method: see :class:`Calibration`.

    Raises:
        ValueError: when the lengths differ or a value is invalid.
    """
    p = np.asarray(params, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 11:
        raise ValueError(f"params must have shape (c, 11), got {p.shape}")
    if not len(sizes) == len(rms_px) == len(n_points) == len(p):
        raise ValueError("params, sizes, rms_px and n_points need one entry per camera")
    cams = [CameraCalibration(p[i], tuple(sizes[i]), rms_px[i], n_points[i]) for i in range(len(p))]  # type: ignore[arg-type]
    return Calibration(cameras=cams, created=now_iso(), method=method)

"""The calibration file: versioned JSON holding each camera's model.

Version 2 (written) adds each camera's model (:mod:`.camera`: K with one
focal length and the principal point, radial distortion, R, t) and the
calibration report::

    {"format": "armcap-calibration", "version": 2,
     "method": "poses-motion-bundle", "created": "...",
     "cameras": [{"name": "left", "size": [640, 480],
                  "K": [[f, 0, cx], [0, f, cy], [0, 0, 1]], "dist": [k1, k2],
                  "R": [[...], [...], [...]], "t": [tx, ty, tz],
                  "dlt": [p1, ..., p11], "rms_px": 0.9, "n_points": 2400,
                  "rejected_points": 12}, ...],
     "report": {...}}

There ``dlt`` is the pinhole camera ``K [R | t]`` (p12 = 1) of *undistorted*
pixels (:meth:`Calibration.undistort`), derived from the model; a version-2
camera without ``K`` is a plain DLT camera (a pose-only calibration).

Version 1::

    {"format": "armcap-calibration", "version": 1,
     "method": "poses-dlt", "created": "2024-05-01T12:00:00+00:00",
     "cameras": [{"name": "left", "size": [640, 480],
                  "dlt": [p1, ..., p11], "rms_px": 0.8, "n_points": 18},
                 {"name": "right", ...}]}

Cameras are in camera index order (0 = ``--left``, 1 = ``--right``). The
DLT parameters are the 11 of eqs. 6-7 for corner-origin pixel coordinates
(docs/design.md) and body-frame 3D coordinates.

Version 1 (still read) is version 2 without models or report: plain DLT
cameras of the tracked pixels. The reader dispatches on ``version`` through
:data:`_CAMERA_READERS`, one function per version turning a camera object
into a :class:`CameraCalibration`.
"""

from __future__ import annotations

import datetime as _dt
import functools
import json
import math
import os
from dataclasses import dataclass
from typing import Any, Callable, Sequence

import numpy as np
import numpy.typing as npt

from armcap.files import atomic_write, read_json
from armcap.types import FloatArray

from .camera import Camera, distort_points, undistort_points
from .dlt import CalibrationError, decompose

FORMAT = "armcap-calibration"
#: The version this module writes.
VERSION = 2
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
        camera: the camera model (version 2), or None for a plain DLT camera;
            when given, ``dlt`` is its pinhole DLT of undistorted pixels.

    Raises:
        ValueError: (on construction) for a wrong-length or non-finite
            ``dlt``, a non-positive size, a negative or non-finite error.
    """

    dlt: FloatArray
    size: tuple[int, int]
    rms_px: float
    n_points: int
    rejected: int = 0
    camera: Camera | None = None

    def __post_init__(self) -> None:
        if self.camera is not None:
            self.dlt = self.camera.dlt()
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
    report: dict[str, Any] | None = None

    @property
    def params(self) -> FloatArray:
        """(c, 11) float: every camera's DLT for triangulation, of undistorted pixels (:meth:`undistort`)."""
        return np.stack([cam.dlt for cam in self.cameras])

    @functools.cached_property
    def intrinsics(self) -> FloatArray | None:
        """(c, 5) float ``(f, cx, cy, k1, k2)`` per camera, or None when no camera has distortion (computed once)."""
        models = [cam.camera for cam in self.cameras]
        if all(m is None or (m.k1 == 0.0 and m.k2 == 0.0) for m in models):
            return None
        return np.array([[m.f, m.cx, m.cy, m.k1, m.k2] if m is not None else [1.0, 0.0, 0.0, 0.0, 0.0]
                         for m in models])

    def undistort(self, points: npt.ArrayLike) -> FloatArray:
        """Tracked pixels into the pinhole pixels that :attr:`params` project to.

        Args:
            points : (c, ..., 2) float, camera k's pixels first; nan stays nan.

        Returns:
            (c, ..., 2) float; the input itself when no camera has distortion.
        """
        pts, intr = self._per_camera(points), self.intrinsics
        return pts if intr is None else undistort_points(pts, intr)

    def distort(self, points: npt.ArrayLike) -> FloatArray:
        """Pinhole pixels (e.g. projections through :attr:`params`) into tracked pixels.

        Args:
            points : (c, ..., 2) float; nan stays nan.

        Returns:
            (c, ..., 2) float; the input itself when no camera has distortion.
        """
        pts, intr = self._per_camera(points), self.intrinsics
        return pts if intr is None else distort_points(pts, intr)

    def _per_camera(self, points: npt.ArrayLike) -> FloatArray:
        pts = np.asarray(points, dtype=np.float64)
        if pts.ndim < 2 or pts.shape[0] != len(self.cameras) or pts.shape[-1] != 2:
            raise ValueError(f"points must have shape ({len(self.cameras)}, ..., 2), got {pts.shape}")
        return pts

    @property
    def sizes(self) -> list[tuple[int, int]]:
        """The (w, h) of every camera."""
        return [cam.size for cam in self.cameras]

    def summary(self) -> str:
        """One line per camera: name, points, RMS error, focal length."""
        lines = []
        for i, cam in enumerate(self.cameras):
            try:
                if cam.camera is not None:
                    focal = f", focal {cam.camera.f:.0f} px, k1 {cam.camera.k1:+.3f}"
                else:
                    k, _, _ = decompose(cam.dlt)
                    focal = f", focal {k[0, 0]:.0f}x{k[1, 1]:.0f} px"
            except CalibrationError:
                focal = ""
            lines.append(f"{camera_name(i)} camera: {cam.n_points} points, rms {cam.rms_px:.2f} px{focal}")
        return "\n".join(lines)


def _camera_dict(i: int, cam: CameraCalibration) -> dict[str, Any]:
    out: dict[str, Any] = {"name": camera_name(i), "size": [cam.size[0], cam.size[1]]}
    if cam.camera is not None:
        m = cam.camera
        out.update(K=m.K.tolist(), dist=[m.k1, m.k2], R=m.R.tolist(), t=m.t.tolist())
    out.update(dlt=[float(v) for v in cam.dlt], rms_px=cam.rms_px, n_points=cam.n_points,
               rejected_points=cam.rejected)
    return out


def calibration_to_dict(calib: Calibration) -> dict[str, Any]:
    """The version-2 JSON object of a calibration."""
    data: dict[str, Any] = {
        "format": FORMAT,
        "version": VERSION,
        "method": calib.method,
        "created": calib.created,
        "cameras": [_camera_dict(i, cam) for i, cam in enumerate(calib.cameras)],
    }
    if calib.report is not None:
        data["report"] = calib.report
    return data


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


def _matrix(value: object, shape: tuple[int, ...]) -> FloatArray | None:
    """``value`` as a finite float array of ``shape``, or None."""
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        return None
    return arr if arr.shape == shape and np.isfinite(arr).all() else None


def _camera_v2(obj: object, where: str) -> CameraCalibration:
    """Read one version-2 camera object: a version-1 camera, plus its model when ``K`` is present.

    Raises:
        CalibrationError: naming ``where`` and the bad field.
    """
    cam = _camera_v1(obj, where)
    assert isinstance(obj, dict)
    if "K" not in obj:
        return cam
    k, rot, t = _matrix(obj.get("K"), (3, 3)), _matrix(obj.get("R"), (3, 3)), _matrix(obj.get("t"), (3,))
    dist = _matrix(obj.get("dist"), (2,))
    for name, value, what in (("K", k, "a 3x3 matrix"), ("R", rot, "a 3x3 rotation"), ("t", t, "3 numbers"),
                              ("dist", dist, "2 numbers [k1, k2]")):
        if value is None:
            raise CalibrationError(f"{where}: \"{name}\" must be {what}")
    assert k is not None and rot is not None and t is not None and dist is not None
    if abs(k[0, 1]) > 1e-9 or abs(k[0, 0] - k[1, 1]) > 1e-6 * abs(k[0, 0]) or np.any(k[2] != [0, 0, 1]) or k[1, 0] or k[2, 0]:
        raise CalibrationError(f"{where}: \"K\" must be [[f, 0, cx], [0, f, cy], [0, 0, 1]]")
    try:
        model = Camera(k[0, 0], k[0, 2], k[1, 2], dist[0], dist[1], rot, t)
    except ValueError as exc:
        raise CalibrationError(f"{where}: {exc}") from None
    return CameraCalibration(cam.dlt, cam.size, cam.rms_px, cam.n_points, cam.rejected, camera=model)


#: Camera reader of each version this module reads.
_CAMERA_READERS: dict[int, Callable[[object, str], CameraCalibration]] = {1: _camera_v1, 2: _camera_v2}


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
    report = data.get("report")
    if report is not None and not isinstance(report, dict):
        raise CalibrationError(f"{source}: \"report\" must be a JSON object")
    return Calibration(cameras=cams, created=data["created"], method=data["method"], report=report)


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

"""The motion file: JSON Lines, one object per input frame (interface page).

Each record holds every marker's pixel position in each camera, its
body-frame position and confidence, and the VMC bone rotations exactly as
streamed. The file is written to a temporary name and renamed when complete,
so a failed run never leaves a partial file under the output name.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import IO, Any, Iterator, Mapping

import numpy as np

from .errors import ArmcapError
from .files import atomic_write
from .markers import MARKERS
from .types import FloatArray, check_shape


class MotionError(ArmcapError):
    """A motion file that cannot be read."""


def _num(value: float, digits: int) -> float | None:
    return round(value, digits) if math.isfinite(value) else None


def _vec(values: list[float], digits: int) -> list[float] | None:
    if not all(math.isfinite(v) for v in values):
        return None
    return [round(v, digits) for v in values]


def frame_record(
    frame: int,
    time: float,
    image: FloatArray,
    position: FloatArray,
    confidence: FloatArray,
    bones: Mapping[str, np.ndarray],
) -> dict[str, Any]:
    """Build one motion-file record.

    Args:
        frame: the 0-based input frame index.
        time: seconds, frame / the videos' frame rate.
        image : (c, 6, 2) float, pixel positions per camera, nan where lost.
        position : (6, 3) float, body-frame positions, nan where unknown.
        confidence : (6,) float in [0, 1].
        bones: bone name -> (4,) quaternion ``(x, y, z, w)``.

    Raises:
        ValueError: on arrays of the wrong shape.
    """
    image = np.asarray(image, dtype=np.float64)
    position = np.asarray(position, dtype=np.float64)
    confidence = np.asarray(confidence, dtype=np.float64)
    check_shape(image, (None, len(MARKERS), 2), "image")
    check_shape(position, (len(MARKERS), 3), "position")
    check_shape(confidence, (len(MARKERS),), "confidence")
    views, places, sure = image.transpose(1, 0, 2).tolist(), position.tolist(), confidence.tolist()  # Python floats
    markers = {
        name: {
            "image": [_vec(view, 2) for view in views[m]],
            "position": _vec(places[m], 3),
            "confidence": _num(min(max(sure[m], 0.0), 1.0), 3) or 0.0,
        }
        for m, name in enumerate(MARKERS)
    }
    return {
        "frame": int(frame),
        "time": round(float(time), 6),
        "markers": markers,
        "bones": {name: [round(v, 6) for v in np.asarray(q, dtype=np.float64).tolist()] for name, q in bones.items()},
    }


class MotionWriter:
    """Writes a motion file record by record; the file appears only when closed cleanly.

    Use as a context manager: on an exception inside the block nothing is left
    under ``path``.
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)
        self._ctx = atomic_write(self.path)
        self._fh: IO[str] | None = None
        self.count = 0

    def __enter__(self) -> "MotionWriter":
        self._fh = self._ctx.__enter__()
        return self

    def write(self, record: Mapping[str, Any]) -> None:
        """Append one record (a dict as :func:`frame_record` builds)."""
        assert self._fh is not None, "use MotionWriter as a context manager"
        self._fh.write(json.dumps(record, separators=(",", ":")))
        self._fh.write("\n")
        self.count += 1

    def __exit__(self, *exc: Any) -> None:
        self._ctx.__exit__(*exc)


def read_motion(path: str | os.PathLike[str]) -> Iterator[dict[str, Any]]:
    """Yield the records of a motion file in order.

    Raises:
        MotionError: when the file is missing or a line is not JSON.
    """
    try:
        with open(path, encoding="utf-8") as fh:
            for number, line in enumerate(fh, 1):
                if line.strip():
                    try:
                        yield json.loads(line)
                    except json.JSONDecodeError as exc:
                        raise MotionError(f"{os.fspath(path)}:{number}: not a JSON line: {exc}") from None
    except FileNotFoundError:
        raise MotionError(f"motion file {os.fspath(path)!r} does not exist") from None


def record_arrays(record: Mapping[str, Any], n_cameras: int = 2) -> tuple[FloatArray, FloatArray, FloatArray]:
    """A record's markers as arrays: image (c, 6, 2), position (6, 3), confidence (6,), nan for null."""
    image = np.full((n_cameras, len(MARKERS), 2), np.nan)
    position = np.full((len(MARKERS), 3), np.nan)
    confidence = np.zeros(len(MARKERS))
    for m, name in enumerate(MARKERS):
        entry = record["markers"][name]
        for c, point in enumerate(entry["image"][:n_cameras]):
            if point is not None:
                image[c, m] = point
        if entry["position"] is not None:
            position[m] = entry["position"]
        confidence[m] = entry["confidence"]
    return image, position, confidence

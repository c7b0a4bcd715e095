"""ChArUco intrinsics: a board rendered by OpenCV, seen through a known camera, gives its focal length back."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from armcap.calibration.camera import rodrigues
from armcap.calibration.charuco import BoardSpec, calibrate_board, load_intrinsics, save_intrinsics
from armcap.calibration.dlt import CalibrationError

SIZE = (640, 480)
F, CX, CY = 450.0, 318.0, 243.0  # OpenCV pixels (centres at integers)


def _views(spec: BoardSpec, n: int = 8) -> list[np.ndarray]:
    """The board image warped into a pinhole camera at n board poses."""
    px = 100  # board image pixels per square
    cols, rows = spec.squares
    art = spec.board().generateImage((cols * px, rows * px), marginSize=0)
    # Board image pixel (u, v) sits at board point (u, v) * square / px, on the z = 0 plane.
    k = np.array([[F, 0, CX], [0, F, CY], [0, 0, 1.0]])
    scale = np.diag([spec.square / px, spec.square / px, 1.0])
    rng = np.random.default_rng(0)
    out = []
    for i in range(n):
        rot = rodrigues(np.array([rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(-0.2, 0.2)]))
        centre = np.array([cols, rows, 0.0]) * spec.square / 2
        t = np.array([rng.uniform(-0.03, 0.03), rng.uniform(-0.03, 0.03), rng.uniform(0.35, 0.5)]) - rot @ centre
        h = k @ np.column_stack([rot[:, 0], rot[:, 1], t]) @ scale
        img = cv2.warpPerspective(art, h, SIZE, flags=cv2.INTER_LINEAR, borderValue=255)
        out.append(cv2.cvtColor(img, cv2.COLOR_GRAY2BGR))
    return out


def test_board_gives_back_the_focal_length(tmp_path: Path) -> None:
    spec = BoardSpec()
    intr = calibrate_board(_views(spec), spec)
    assert intr.views >= 6
    assert intr.f == pytest.approx(F, rel=0.01)
    assert (intr.cx, intr.cy) == pytest.approx((CX + 0.5, CY + 0.5), abs=5.0)
    assert abs(intr.k1) < 0.05 and intr.rms_px < 1.0
    save_intrinsics(tmp_path / "left.json", intr)
    cam = load_intrinsics(tmp_path / "left.json")
    assert cam.f == intr.f and cam.k1 == intr.k1


def test_too_few_views_and_bad_files_are_refused(tmp_path: Path) -> None:
    spec = BoardSpec()
    blank = [np.full((SIZE[1], SIZE[0], 3), 200, np.uint8)] * 4
    with pytest.raises(CalibrationError, match="found in 0 views"):
        calibrate_board(blank, spec)
    (tmp_path / "bad.json").write_text('{"format": "other"}')
    with pytest.raises(CalibrationError, match="not an armcap intrinsics file"):
        load_intrinsics(tmp_path / "bad.json")
    with pytest.raises(CalibrationError, match="unknown ArUco dictionary"):
        BoardSpec(dictionary="DICT_NOPE").board()

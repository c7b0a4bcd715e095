"""Shared fixtures: one short simulated session written once per test run; two DLT cameras."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")


@pytest.fixture(scope="session")
def session_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A simulated ``slow`` session (20 s, seed 2): left.mp4, right.mp4, colors.json, session.json, truth.npz."""
    from armcap.sim import write_session

    out = tmp_path_factory.mktemp("session")
    write_session(out, scenario="slow", seconds=20.0, seed=2)
    return out


@pytest.fixture(scope="session")
def session_info(session_dir: Path) -> dict:
    return json.loads((session_dir / "session.json").read_text())


@pytest.fixture(scope="session")
def stereo_dlt() -> np.ndarray:
    """(2, 11) float: the DLTs of two cameras 500 units in front of the body frame, turned -/+ 20 deg,
    solved from 20 exact points (focal 600 px, principal point (320, 240), corner-origin pixels)."""
    import cv2

    from armcap.calibration.dlt import solve_dlt

    k = np.array([[600.0, 0.0, 320.0], [0.0, 600.0, 240.0], [0.0, 0.0, 1.0]])
    cal = np.random.default_rng(0).uniform(-150.0, 150.0, size=(20, 3))
    out = []
    for yaw in (-0.35, 0.35):
        rvec = cv2.Rodrigues(cv2.Rodrigues(np.array([0.0, np.pi + yaw, 0.0]))[0])[0].ravel()
        uv, _ = cv2.projectPoints(cal.reshape(-1, 1, 3), rvec, np.array([0.0, 0.0, 500.0]), k, np.zeros(5))
        out.append(solve_dlt(cal, uv.reshape(-1, 2) + 0.5))
    return np.stack(out)

"""Shared fixtures: one short simulated session written once per test run."""

from __future__ import annotations

import json
import os
from pathlib import Path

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

"""Shared steps of the benchmarks: simulate, calibrate and process a session."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from armcap.cli import main as armcap

OUT = Path(__file__).resolve().parent / "out"


def simulated(scenario: str, seed: int, seconds: float | None = None, **kwargs) -> Path:
    """Write (once) and return the folder of a simulated session."""
    name = f"{scenario}-s{seed}" + (f"-{seconds:g}s" if seconds else "")
    folder = OUT / name
    if not (folder / "session.json").exists():
        args = ["simulate", "--out", str(folder), "--scenario", scenario, "--seed", str(seed)]
        if seconds:
            args += ["--seconds", str(seconds)]
        assert armcap(args) == 0, f"simulate {name} failed"
    return folder


def session_info(folder: Path) -> dict:
    return json.loads((folder / "session.json").read_text())


def calibrate(folder: Path, extra: list[str] | None = None) -> Path:
    info = session_info(folder)
    calib = folder / "calibration.json"
    args = ["calibrate", "--left", str(folder / "left.mp4"), "--right", str(folder / "right.mp4"),
            "--colors", str(folder / "colors.json"),
            "--pose-frames", ",".join(str(f) for f in info["pose_frames"]), "--out", str(calib)]
    assert armcap(args + (extra or [])) == 0, f"calibrate {folder.name} failed"
    return calib


def process(folder: Path, calib: Path, extra: list[str] | None = None) -> Path:
    motion = folder / "motion.jsonl"
    args = ["process", "--left", str(folder / "left.mp4"), "--right", str(folder / "right.mp4"),
            "--colors", str(folder / "colors.json"), "--calibration", str(calib), "--out", str(motion)]
    assert armcap(args + (extra or [])) == 0, f"process {folder.name} failed"
    return motion


def load_motion(motion: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """image (n, 2, 6, 2), position (n, 6, 3), confidence (n, 6) of a motion file."""
    from armcap.motion import read_motion, record_arrays

    rows = [record_arrays(rec) for rec in read_motion(motion)]
    return tuple(np.stack(col) for col in zip(*rows))  # type: ignore[return-value]

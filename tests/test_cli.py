"""The ``armcap`` command end to end: real videos, real files, real UDP.

Every bad input must end with exactly one line on stderr, a non-zero exit and
no output file.
"""

from __future__ import annotations

import json
import socket
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest

from armcap.calibration.file import load_calibration
from armcap.evaluate import pose_errors, tracking_errors
from armcap.markers import MARKERS, REFERENCE_COLOURS
from armcap.motion import read_motion, record_arrays


def armcap(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "armcap", *map(str, args)], capture_output=True,
                          text=True, timeout=timeout)


def assert_one_line_error(result: subprocess.CompletedProcess, pattern: str) -> None:
    assert result.returncode != 0
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("armcap: error:"), lines[0]
    assert "Traceback" not in result.stderr
    import re
    assert re.search(pattern, lines[0]), lines[0]


def pose_arg(info: dict) -> str:
    return ",".join(str(f) for f in info["pose_frames"])


@pytest.fixture(scope="module")
def calibrated(session_dir: Path, session_info: dict, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("calib") / "calib.json"
    result = armcap("calibrate", "--left", session_dir / "left.mp4", "--right", session_dir / "right.mp4",
                    "--colors", session_dir / "colors.json", "--pose-frames", pose_arg(session_info), "--out", out)
    assert result.returncode == 0, result.stderr
    assert "reprojection RMS" in result.stdout
    return out


def test_calibration_file(calibrated: Path):
    data = json.loads(calibrated.read_text())
    assert data["format"] == "armcap-calibration" and data["version"] >= 1
    calib = load_calibration(calibrated)
    assert len(calib.cameras) == 2
    for cam in calib.cameras:
        assert tuple(cam.size) == (640, 480)
        assert cam.n_points >= 12
        assert cam.rms_px < 6.0


def test_process_end_to_end(session_dir: Path, session_info: dict, calibrated: Path, tmp_path: Path):
    out = tmp_path / "motion.jsonl"
    result = armcap("process", "--left", session_dir / "left.mp4", "--right", session_dir / "right.mp4",
                    "--colors", session_dir / "colors.json", "--calibration", calibrated, "--out", out)
    assert result.returncode == 0, result.stderr
    records = list(read_motion(out))
    assert len(records) == session_info["n_frames"]
    assert [r["frame"] for r in records] == list(range(len(records)))
    assert records[30]["time"] == pytest.approx(30 / session_info["fps"])
    assert set(records[0]["markers"]) == set(MARKERS)
    for name in ("LeftUpperArm", "LeftLowerArm", "RightUpperArm", "RightLowerArm"):
        q = np.array(records[-1]["bones"][name])
        assert q.shape == (4,) and abs(np.linalg.norm(q) - 1) < 1e-5
    image, position, _ = (np.stack(c) for c in zip(*(record_arrays(r) for r in records)))
    truth = np.load(session_dir / "truth.npz")
    frac = tracking_errors(image, truth["image"], truth["visible"]).within(15.0)
    assert frac.min() >= 0.98, frac
    start, end = session_info["motion_range"]
    summary = pose_errors(position[start:end], truth["points3d"][start:end]).summary()
    assert summary["direction_median"] <= 6.5, summary  # measured 5.5 (benchmarks: pooled 5.1)
    assert summary["elbow_median"] <= 4.0, summary  # measured 2.5


def test_process_streams_vmc(session_dir: Path, calibrated: Path, tmp_path: Path):
    from pythonosc.osc_bundle import OscBundle

    receiver = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    receiver.bind(("127.0.0.1", 0))
    receiver.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 22)
    port = receiver.getsockname()[1]
    out = tmp_path / "motion.jsonl"
    result = armcap("process", "--left", session_dir / "left.mp4", "--right", session_dir / "right.mp4",
                    "--colors", session_dir / "colors.json", "--calibration", calibrated, "--out", out,
                    "--vmc", f"127.0.0.1:{port}")
    assert result.returncode == 0, result.stderr
    receiver.settimeout(0.5)
    bundles = []
    try:
        while True:
            bundles.append(OscBundle(receiver.recv(65536)))
    except socket.timeout:
        pass
    receiver.close()
    n = sum(1 for _ in read_motion(out))
    assert len(bundles) >= 0.95 * n
    names = {m.params[0] for m in bundles[-1] if m.address == "/VMC/Ext/Bone/Pos"}
    assert {"LeftUpperArm", "LeftLowerArm", "RightUpperArm", "RightLowerArm"} <= names


def test_demo_headless_streams(tmp_path: Path):
    receiver = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    receiver.bind(("127.0.0.1", 0))
    port = receiver.getsockname()[1]
    result = armcap("demo", "--no-gui", "--seconds", "3", "--vmc", f"127.0.0.1:{port}")
    assert result.returncode == 0, result.stderr
    assert "fps" in result.stderr and "markers tracked" in result.stderr
    receiver.settimeout(0.2)
    count = 0
    try:
        while True:
            receiver.recv(65536)
            count += 1
    except socket.timeout:
        pass
    receiver.close()
    assert count >= 45  # about 30 bundles a second for 3 s


def test_simulate_writes_a_session(tmp_path: Path):
    out = tmp_path / "sim"
    result = armcap("simulate", "--out", out, "--seconds", "10", "--seed", "5")
    assert result.returncode == 0, result.stderr
    for name in ("left.mp4", "right.mp4", "colors.json", "session.json", "truth.npz"):
        assert (out / name).exists(), name
    info = json.loads((out / "session.json").read_text())
    cap = cv2.VideoCapture(str(out / "left.mp4"))
    assert int(cap.get(cv2.CAP_PROP_FRAME_COUNT)) == info["n_frames"] == 300
    assert json.loads((out / "colors.json").read_text()) == REFERENCE_COLOURS


# --- bad input: one line, non-zero exit, no output file ---------------------------------------


def _calibrate(session_dir, info, out, **over):
    args = {"--left": session_dir / "left.mp4", "--right": session_dir / "right.mp4",
            "--colors": session_dir / "colors.json", "--pose-frames": pose_arg(info), "--out": out}
    args.update(over)
    return armcap("calibrate", *[x for kv in args.items() for x in kv])


def _rewrite(src: Path, dst: Path, *, keep=None, size=None, frames=None) -> Path:
    """Copy a video, blanking the frames ``keep`` rejects, resizing, or cutting it short."""
    cap = cv2.VideoCapture(str(src))
    fps = cap.get(cv2.CAP_PROP_FPS)
    w, h = size or (int(cap.get(cv2.CAP_PROP_FRAME_WIDTH)), int(cap.get(cv2.CAP_PROP_FRAME_HEIGHT)))
    writer = cv2.VideoWriter(str(dst), cv2.VideoWriter_fourcc(*"mp4v"), fps, (w, h))
    i = 0
    while True:
        ok, frame = cap.read()
        if not ok or (frames is not None and i >= frames):
            break
        if size:
            frame = cv2.resize(frame, size)
        if keep is not None and not keep(i):
            frame[:] = 90
        writer.write(frame)
        i += 1
    writer.release()
    return dst


def test_missing_video(session_dir, session_info, tmp_path):
    out = tmp_path / "c.json"
    r = _calibrate(session_dir, session_info, out, **{"--left": tmp_path / "none.mp4"})
    assert_one_line_error(r, "does not exist")
    assert not out.exists()


def test_unreadable_video(session_dir, session_info, tmp_path):
    bad = tmp_path / "bad.mp4"
    bad.write_bytes(b"\x00not a video" * 100)
    out = tmp_path / "c.json"
    assert_one_line_error(_calibrate(session_dir, session_info, out, **{"--right": bad}), "cannot be opened|no readable frames|no frames")
    assert not out.exists()


def test_videos_of_different_sizes(session_dir, session_info, tmp_path):
    small = _rewrite(session_dir / "right.mp4", tmp_path / "small.mp4", size=(320, 240))
    out = tmp_path / "c.json"
    assert_one_line_error(_calibrate(session_dir, session_info, out, **{"--right": small}), "differ in frame size")
    assert not out.exists()


def test_videos_of_different_lengths(session_dir, session_info, tmp_path):
    short = _rewrite(session_dir / "right.mp4", tmp_path / "short.mp4", frames=session_info["n_frames"] - 10)
    out = tmp_path / "c.json"
    assert_one_line_error(_calibrate(session_dir, session_info, out, **{"--right": short}), "differ in length")
    assert not out.exists()


def test_colours_missing_marker(session_dir, session_info, tmp_path):
    colours = dict(REFERENCE_COLOURS)
    del colours["right_elbow"]
    path = tmp_path / "colors.json"
    path.write_text(json.dumps(colours))
    out = tmp_path / "c.json"
    assert_one_line_error(_calibrate(session_dir, session_info, out, **{"--colors": path}), "lacks right_elbow")
    assert not out.exists()


def test_colours_malformed(session_dir, session_info, tmp_path):
    path = tmp_path / "colors.json"
    path.write_text(json.dumps(dict(REFERENCE_COLOURS, left_hand="blue")))
    out = tmp_path / "c.json"
    assert_one_line_error(_calibrate(session_dir, session_info, out, **{"--colors": path}), "left_hand.*#rrggbb")
    assert not out.exists()


def test_pose_frames_beyond_the_end(session_dir, session_info, tmp_path):
    frames = session_info["pose_frames"][:3] + [session_info["n_frames"] + 50]
    out = tmp_path / "c.json"
    r = _calibrate(session_dir, session_info, out, **{"--pose-frames": ",".join(map(str, frames))})
    assert_one_line_error(r, "beyond the end")
    assert not out.exists()


@pytest.mark.parametrize("value", ["1,2,3", "a,b,c,d", "40,30,50,60"])
def test_pose_frames_malformed(session_dir, session_info, tmp_path, value):
    out = tmp_path / "c.json"
    assert_one_line_error(_calibrate(session_dir, session_info, out, **{"--pose-frames": value}), "pose-frames")
    assert not out.exists()


def test_degenerate_calibration_coplanar(session_dir, session_info, tmp_path):
    """Only the T-pose and arms-up poses seen: every calibration point lies on the plane z = 0."""
    f1, f2, f3, f4 = session_info["pose_frames"]
    def keep(i: int) -> bool:
        return i < (f1 + f2) // 2 or abs(i - f3) < 25

    left = _rewrite(session_dir / "left.mp4", tmp_path / "l.mp4", keep=keep)
    right = _rewrite(session_dir / "right.mp4", tmp_path / "r.mp4", keep=keep)
    out = tmp_path / "c.json"
    r = _calibrate(session_dir, session_info, out, **{"--left": left, "--right": right})
    assert_one_line_error(r, "plane|coplanar|too few|only")
    assert not out.exists()


def test_no_tpose(session_dir, session_info, tmp_path):
    left = _rewrite(session_dir / "left.mp4", tmp_path / "l.mp4", keep=lambda i: False)
    right = _rewrite(session_dir / "right.mp4", tmp_path / "r.mp4", keep=lambda i: False)
    out = tmp_path / "c.json"
    assert_one_line_error(_calibrate(session_dir, session_info, out, **{"--left": left, "--right": right}), "T-pose")
    assert not out.exists()


def test_process_bad_calibration_file(session_dir, tmp_path):
    bad = tmp_path / "calib.json"
    bad.write_text('{"format": "something else"}')
    out = tmp_path / "m.jsonl"
    r = armcap("process", "--left", session_dir / "left.mp4", "--right", session_dir / "right.mp4",
               "--colors", session_dir / "colors.json", "--calibration", bad, "--out", out)
    assert_one_line_error(r, "calibration")
    assert not out.exists()


def test_process_no_tpose_leaves_no_file(session_dir, calibrated, tmp_path):
    left = _rewrite(session_dir / "left.mp4", tmp_path / "l.mp4", keep=lambda i: i > 5)
    right = _rewrite(session_dir / "right.mp4", tmp_path / "r.mp4", keep=lambda i: i > 5)
    out = tmp_path / "m.jsonl"
    r = armcap("process", "--left", left, "--right", right, "--colors", session_dir / "colors.json",
               "--calibration", calibrated, "--out", out)
    assert_one_line_error(r, "T-pose")
    assert not out.exists()
    assert list(tmp_path.glob("*.jsonl*")) == []


def test_bad_vmc_destination(session_dir, calibrated, tmp_path):
    out = tmp_path / "m.jsonl"
    r = armcap("process", "--left", session_dir / "left.mp4", "--right", session_dir / "right.mp4",
               "--colors", session_dir / "colors.json", "--calibration", calibrated, "--out", out,
               "--vmc", "localhost:99999")
    assert_one_line_error(r, "VMC destination")
    assert not out.exists()


def test_output_folder_missing(session_dir, session_info, tmp_path):
    r = _calibrate(session_dir, session_info, tmp_path / "no" / "c.json")
    assert_one_line_error(r, "does not exist")


def test_unknown_command():
    assert_one_line_error(armcap("fly"), "invalid choice")


def test_smoothing_is_on_by_default_and_off_turns_it_off():
    import argparse

    from armcap.cli import _pose_options, pose_settings
    from armcap.smoothing import BETA, MIN_CUTOFF

    parser = argparse.ArgumentParser()
    _pose_options(parser)
    assert pose_settings(parser.parse_args([]))["smoothing"] == (MIN_CUTOFF, BETA)
    assert pose_settings(parser.parse_args(["--smooth", "off"]))["smoothing"] is None
    assert pose_settings(parser.parse_args(["--smooth", "2"]))["smoothing"] == (2.0, BETA)


@pytest.mark.parametrize("option, value", [("--smooth", "0"), ("--smooth", "1,x"), ("--smooth", "1,2,3"),
                                           ("--hold", "-1"), ("--ease", "inf"), ("--arms", "best")])
def test_bad_pose_options(option, value, tmp_path):
    out = tmp_path / "m.jsonl"
    r = armcap("process", "--left", "a.mp4", "--right", "b.mp4", "--colors", "c.json", "--calibration", "d.json",
               "--out", out, option, value)
    assert_one_line_error(r, f"argument {option}")
    assert not out.exists()

"""Live capture: real cv2.VideoCapture on video files paced like cameras, real threads, the real CLI."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import cv2
import numpy as np
import pytest

from armcap.live import CameraConfig, CameraLost, CameraState, LiveError, LivePair, open_camera, stop_on_interrupt
from armcap.sources import SourceError, open_pair

SIZE = (64, 48)


def write_video(path: Path, n: int, fps: float = 30.0, size: tuple[int, int] = SIZE) -> str:
    """A real MJPG video whose frame i has brightness i (mod 250)."""
    w, h = size
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), fps, (w, h))
    assert writer.isOpened()
    for i in range(n):
        writer.write(np.full((h, w, 3), i % 250, np.uint8))
    writer.release()
    return str(path)


# -- live pairs over real, paced video files -----------------------------------------------

def test_live_pair_delivers_paired_frames_and_status(tmp_path):
    left = write_video(tmp_path / "l.avi", 200)
    right = write_video(tmp_path / "r.avi", 200)
    with LivePair([CameraConfig(left), CameraConfig(right)], depth=4) as live:
        assert live.size == SIZE and live.fps == pytest.approx(30.0) and live.n_frames is None
        assert live.pairer.tolerance == pytest.approx(0.5 / 30)
        pairs = [live.read_pair() for _ in range(15)]
        images = live.read()
        status = live.status()
    assert all(p.skew <= 0.5 / 30 for p in pairs)
    assert all(b > a for a, b in zip([p.time for p in pairs], [p.time for p in pairs[1:]]))
    assert [im.shape for im in images] == [(48, 64, 3)] * 2
    assert status.all_open and status.pairs == 16
    for cam in status.cameras:
        assert cam.state is CameraState.OPEN and cam.fourcc == "MJPG"
        assert (cam.width, cam.height, cam.fps) == (64, 48, 30.0)
        assert 10 < cam.fps_measured < 45  # paced at 30 fps; loose: the test machine is shared
        # every frame grabbed is paired, dropped, unpaired or still waiting for its partner
        assert cam.paired + cam.dropped + cam.unpaired <= cam.frames <= cam.paired + cam.dropped + cam.unpaired + 9
    assert "open" in status.summary()


def test_frames_not_read_in_time_are_counted_dropped(tmp_path):
    left = write_video(tmp_path / "l.avi", 200)
    right = write_video(tmp_path / "r.avi", 200)
    with LivePair([CameraConfig(left), CameraConfig(right)], depth=1) as live:
        live.read_pair()
        time.sleep(0.5)  # about 15 frames come while nobody reads
        pair = live.read_pair()
        status = live.status()
    dropped = [cam.dropped for cam in status.cameras]
    assert dropped[0] == dropped[1] and dropped[0] >= 5
    assert time.monotonic() - pair.time < 0.5  # the newest pair, not one from before the pause


def test_a_slower_camera_leaves_the_faster_ones_extra_frames_unpaired(tmp_path):
    left = write_video(tmp_path / "l.avi", 200, fps=30.0)
    right = write_video(tmp_path / "r.avi", 200, fps=15.0)
    with LivePair([CameraConfig(left, fps=30.0), CameraConfig(right, fps=15.0)], depth=50) as live:
        assert live.fps == 15.0
        pairs = [live.read_pair() for _ in range(10)]
        status = live.status()
    assert all(p.skew <= 0.5 / 30 for p in pairs)
    fast, slow = status.cameras
    assert fast.unpaired >= 6 and fast.unpaired >= 0.5 * slow.paired  # about one in two
    assert slow.unpaired <= 3


def test_a_camera_that_disappears_is_reported_and_reopened(tmp_path):
    short = write_video(tmp_path / "l.avi", 12)  # ends after 0.4 s: its reads fail, like an unplugged camera
    gone = tmp_path / "gone.avi"
    right = write_video(tmp_path / "r.avi", 300)
    with LivePair([CameraConfig(short), CameraConfig(right)], timeout=0.6, retry=0.2) as live:
        live.read_pair()
        os.rename(short, gone)  # the camera is unplugged: the opener fails until it returns
        with pytest.raises(CameraLost) as lost:
            for _ in range(60):
                live.read_pair()
        assert lost.value.camera == 0 and isinstance(lost.value, SourceError)
        status = live.status().cameras[0]
        assert status.state in (CameraState.FAILED, CameraState.REOPENING)
        assert "does not exist" in (status.last_error or "")
        assert not live.status().all_open
        os.rename(gone, short)  # plugged in again
        deadline = time.monotonic() + 5.0
        while True:
            try:
                pair = live.read_pair(timeout=0.6)
                break
            except CameraLost:
                assert time.monotonic() < deadline, "the camera was not reopened"
        status = live.status().cameras[0]
    assert status.state is CameraState.OPEN and status.reopens >= 1
    assert pair.skew <= 0.5 / 30


def test_opener_failing_for_a_while(tmp_path):
    """A camera whose opener fails (raises) for a while, then works: the same pair carries on."""
    left = write_video(tmp_path / "l.avi", 9)
    right = write_video(tmp_path / "r.avi", 300)
    failing = {"on": False}

    def opener(config: CameraConfig) -> cv2.VideoCapture:
        if failing["on"] and config.source == left:
            raise OSError("device busy")
        return open_camera(config)

    with LivePair([CameraConfig(left), CameraConfig(right)], opener, timeout=0.5, retry=0.2) as live:
        failing["on"] = True
        with pytest.raises(CameraLost, match="device busy"):
            for _ in range(60):
                live.read_pair()
        failing["on"] = False
        time.sleep(1.0)
        assert live.read_pair(timeout=2.0) is not None
        assert live.status().cameras[0].reopens >= 1


def test_close_wakes_a_blocked_read(tmp_path):
    import threading

    left = write_video(tmp_path / "l.avi", 300)
    right = write_video(tmp_path / "r.avi", 300)
    live = LivePair([CameraConfig(left), CameraConfig(right)], timeout=30.0)
    got: list[object] = []

    def consume() -> None:
        while (images := live.read()) is not None:
            got.append(images)
        got.append(None)

    reader = threading.Thread(target=consume)
    reader.start()
    time.sleep(0.3)
    live.close()
    reader.join(timeout=5.0)
    assert not reader.is_alive() and got[-1] is None and len(got) >= 2
    assert live.read() is None
    assert [cam.state for cam in live.status().cameras] == [CameraState.CLOSED] * 2


def test_no_pair_within_the_timeout_is_a_live_error(tmp_path):
    left = write_video(tmp_path / "l.avi", 300)
    right = write_video(tmp_path / "r.avi", 300)
    # a tolerance no two real grabs meet: both cameras deliver, nothing pairs
    with LivePair([CameraConfig(left), CameraConfig(right)], timeout=0.3, tolerance=1e-9) as live:
        with pytest.raises(LiveError) as error:
            live.read_pair()
        assert not isinstance(error.value, CameraLost)
        assert all(cam.unpaired > 0 for cam in live.status().cameras) or live.status().cameras[0].unpaired > 0


def test_cameras_of_different_sizes_are_refused(tmp_path):
    left = write_video(tmp_path / "l.avi", 10)
    right = write_video(tmp_path / "r.avi", 10, size=(32, 24))
    with pytest.raises(SourceError, match="one resolution"):
        LivePair([CameraConfig(left), CameraConfig(right)])


def test_missing_camera_fails_at_once():
    start = time.monotonic()
    with pytest.raises(SourceError, match="^camera 7 could not be opened$"):
        LivePair([CameraConfig(7), CameraConfig(8)])
    with pytest.raises(ValueError, match="simulator"):
        LivePair([CameraConfig("sim"), CameraConfig(1)])
    assert time.monotonic() - start < 5.0


def test_open_pair_routes_camera_indices_to_live(tmp_path):
    left = write_video(tmp_path / "l.avi", 100)
    right = write_video(tmp_path / "r.avi", 100)
    with open_pair([left, right]) as files:
        assert files.n_frames == 100
    with pytest.raises(SourceError, match="^camera 5 could not be opened$"):
        open_pair([5, right])


def _calibration_files(folder: Path) -> tuple[Path, Path]:
    from armcap.calibration.file import make_calibration, save_calibration
    from armcap.markers import REFERENCE_COLOURS, save_colours

    colours = folder / "colors.json"
    save_colours(colours, REFERENCE_COLOURS)
    k = np.array([[500.0, 0, 320], [0, 500, 240], [0, 0, 1]])
    dlts = []
    for x in (-300.0, 300.0):
        p = k @ np.hstack([np.eye(3), [[x], [0.0], [2000.0]]])
        dlts.append((p / p[2, 3]).ravel()[:11])
    calib = folder / "calib.json"
    save_calibration(calib, make_calibration(np.array(dlts), [(640, 480)] * 2, [0.5, 0.5], [18, 18]))
    return colours, calib


@pytest.mark.parametrize("command", ["process", "calibrate"])
def test_cli_on_cameras_that_are_not_there(tmp_path, command):
    if sys.platform.startswith("linux") and any(os.path.exists(f"/dev/video{i}") for i in range(2)):
        pytest.skip("this machine has a camera device")
    colours, calib = _calibration_files(tmp_path)
    out = tmp_path / "out.json"
    extra = (["--calibration", str(calib)] if command == "process" else ["--pose-frames", "30,90,150,210"])
    result = subprocess.run(
        [sys.executable, "-m", "armcap", command, "--left", "0", "--right", "1", "--colors", str(colours),
         *extra, "--out", str(out)],
        capture_output=True, text=True, timeout=60,
    )
    assert result.returncode == 2
    assert result.stderr.strip().splitlines() == ["armcap: error: camera 0 could not be opened"], result.stderr
    assert result.stdout == ""
    assert not out.exists() and not list(tmp_path.glob(".out*"))


def test_live_pair_feeds_the_pipeline(tmp_path):
    """Simulated camera views played live (paced, looping) through run_source until closed from another thread."""
    import threading

    from armcap.calibration.file import make_calibration
    from armcap.pipeline import Pipeline, run_source
    from armcap.sim import Session

    session = Session("slow", 10.0, 2)
    paths = [tmp_path / "left.avi", tmp_path / "right.avi"]
    writers = [cv2.VideoWriter(str(p), cv2.VideoWriter_fourcc(*"MJPG"), 30.0, tuple(session.size)) for p in paths]
    for i in range(8):  # the performer stands in the T-pose: a short loop is a still camera view
        for writer, image in zip(writers, session.render(i)):
            writer.write(image)
    for writer in writers:
        writer.release()
    session.close()
    dlts = [np.asarray(cam["P_body"]) for cam in session.info()["cameras"]]
    calib = make_calibration([(p / p[2, 3]).ravel()[:11] for p in dlts], [tuple(session.size)] * 2, [0.5] * 2, [18] * 2)
    live = LivePair([CameraConfig(str(p)) for p in paths], timeout=5.0)
    pipeline = Pipeline(session.colours, calib, particles=300)
    pipeline.check_size(live.size)
    stopper = threading.Timer(2.5, live.close)
    stopper.start()
    try:
        stats = run_source(live, pipeline)
    finally:
        stopper.cancel()
        live.close()
    assert stats.frames >= 5
    assert stats.triangulated_fraction > 0.8
    status = live.status()
    assert status.pairs == stats.frames and all(cam.reopens >= 1 for cam in status.cameras)  # the loop reopened


def test_ctrl_c_ends_a_live_stream_and_keeps_the_run(tmp_path):
    """A real SIGINT: the first ends the stream (read() -> None), the run returns normally."""
    import signal
    import threading

    left = write_video(tmp_path / "l.avi", 300)
    right = write_video(tmp_path / "r.avi", 300)
    got = 0
    before = signal.getsignal(signal.SIGINT)  # SIG_IGN where the tests run in the background
    with LivePair([CameraConfig(left), CameraConfig(right)], timeout=10.0) as live:
        timer = threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT))
        with stop_on_interrupt(live):
            timer.start()
            while live.read() is not None:
                got += 1
        timer.join()
    assert got >= 3
    assert signal.getsignal(signal.SIGINT) is before  # put back

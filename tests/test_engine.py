"""The engine on real sources: the simulator streaming VMC to a real UDP receiver, video files that go away."""

from __future__ import annotations

import os
import socket
import time
from pathlib import Path

import cv2
import numpy as np
import pytest

from armcap.engine import Engine, EngineError, simulator_session, source_opener
from armcap.live import CameraConfig
from armcap.markers import MARKERS, REFERENCE_COLOURS
from armcap.sources import SimulatorSource, VideoPair
from armcap.ui.preview import stats_line



def wait_for(condition, timeout: float = 20.0) -> None:
    end = time.perf_counter() + timeout
    while not condition():
        if time.perf_counter() > end:
            raise AssertionError("timed out")
        time.sleep(0.02)


@pytest.fixture(scope="module")
def session():
    return simulator_session()


@pytest.fixture(scope="module")
def videos(tmp_path_factory: pytest.TempPathFactory, session) -> tuple[Path, Path]:
    """Two frame-aligned mp4s of the simulator's first 24 frames (the T-pose)."""
    folder = tmp_path_factory.mktemp("videos")
    paths = folder / "left.mp4", folder / "right.mp4"
    writers = [cv2.VideoWriter(str(p), cv2.VideoWriter_fourcc(*"mp4v"), 30.0, tuple(session.size)) for p in paths]
    for i in range(24):
        for writer, image in zip(writers, session.render(i)):
            writer.write(image)
    for writer in writers:
        writer.release()
    return paths


def test_streams_vmc_from_the_simulator_to_a_udp_receiver(session) -> None:
    rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    rx.bind(("127.0.0.1", 0))
    rx.settimeout(0.1)
    engine = Engine(lambda: SimulatorSource(session), session.colours, session.true_calibration(),
                    destinations=[("127.0.0.1", rx.getsockname()[1])], particles=300, realtime=False)
    engine.set_sending(True)
    with engine:
        wait_for(lambda: engine.stats().sent >= 10)
        data = rx.recv(65536)
        snap = engine.latest()
        stats = engine.stats()
    rx.close()
    assert data.startswith(b"#bundle")
    assert stats.running and stats.sending and stats.status == "tracking" and stats.error is None
    assert stats.fps > 0 and stats.tracked == 6 and 0 < stats.latency_ms <= stats.latency_p99_ms
    assert len(snap.images) == 2 and snap.result is not None and snap.particles.shape[:2] == (2, len(MARKERS))
    err = np.linalg.norm(snap.state.points - session.truth.image[snap.frame], axis=-1)
    assert np.nanmax(err) < 15.0  # the snapshot's estimates belong to its images
    after = engine.stats()
    assert not after.running and after.status == "stopped"


def test_tracks_without_a_calibration_and_keeps_history(session) -> None:
    engine = Engine(lambda: SimulatorSource(session), REFERENCE_COLOURS, particles=300, realtime=False, history=20)
    with pytest.raises(EngineError, match="calibrated"):
        engine.set_sending(True)
    with engine:
        wait_for(lambda: len(engine.recent(30)[0]) >= 20)
        frames, points, conf = engine.recent(30)
    assert len(frames) == 20 and np.all(np.diff(frames) == 1)
    assert points.shape == (20, 2, 6, 2) and conf.shape == (20, 2, 6)
    assert engine.latest().result is None and engine.latest().state is not None


def test_listeners_hear_of_every_new_frame_until_removed(session) -> None:
    engine = Engine(lambda: SimulatorSource(session), REFERENCE_COLOURS, particles=100, realtime=False)
    heard: list[int] = []
    def listener() -> None:
        heard.append(engine.latest().seq)
    engine.add_listener(listener)
    with engine:
        wait_for(lambda: len(heard) >= 10)
        engine.remove_listener(listener)
        count = len(heard)
        wait_for(lambda: engine.latest().seq >= heard[-1] + 5)
    assert heard[:count] == list(range(1, count + 1)) and len(heard) <= count + 1  # one may have been on its way
    engine.remove_listener(listener)  # again: no error


def test_a_video_that_goes_away_is_reported_and_reopened(videos, session) -> None:
    left, right = videos
    engine = Engine(lambda: VideoPair([str(left), str(right)]), session.colours, session.true_calibration(),
                    particles=300, realtime=True, reopen_delay=0.05)
    with engine:
        wait_for(lambda: engine.stats().frames >= 5)
        gone = left.with_suffix(".gone")
        os.rename(left, gone)  # at its end the video is opened again, and is not there
        try:
            wait_for(lambda: engine.stats().error is not None)
            stats = engine.stats()
            assert "does not exist" in stats.error and stats.status.startswith("cannot open")
            assert "does not exist" in stats_line(stats)
            stalled = stats.frames
            time.sleep(0.3)
            assert engine.stats().frames <= stalled + 2
        finally:
            os.rename(gone, left)
        wait_for(lambda: engine.stats().reopens >= 1 and engine.stats().frames > stalled + 5)
        stats = engine.stats()
    assert stats.error is None and stats.status == "tracking"


def test_bad_arguments() -> None:
    with pytest.raises(EngineError):
        Engine("not callable", REFERENCE_COLOURS)  # type: ignore[arg-type]
    with pytest.raises(EngineError, match="six markers"):
        Engine(lambda: None, {"right_hand": "#ff0000"})  # type: ignore[arg-type, return-value]
    with pytest.raises(EngineError, match="both"):
        source_opener([CameraConfig("sim"), CameraConfig(0)])


def test_a_live_camera_that_goes_away_is_reported_and_comes_back(videos, session) -> None:
    from armcap.live import LivePair

    left, right = videos
    cams = [CameraConfig(str(left)), CameraConfig(str(right))]  # video files paced as cameras
    engine = Engine(lambda: LivePair(cams, timeout=0.4, retry=0.2), session.colours, session.true_calibration(),
                    particles=300)
    with engine:
        wait_for(lambda: engine.stats().frames >= 5 and engine.stats().source_status is not None)
        assert "open" in engine.stats().source_status
        gone = left.with_suffix(".away")
        os.rename(left, gone)  # the file ends and cannot be opened again
        try:
            wait_for(lambda: engine.stats().status.startswith("a camera is lost"))
            stats = engine.stats()
            assert "does not exist" in stats.error and "left.mp4" in stats.error
            assert "left.mp4" in stats_line(stats)
        finally:
            os.rename(gone, left)
        frames = engine.stats().frames
        wait_for(lambda: engine.stats().frames > frames + 10 and engine.stats().error is None)
        assert engine.stats().status == "tracking"

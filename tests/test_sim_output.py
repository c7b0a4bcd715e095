"""write_session: videos read back, colours, session info, truth, no partial files."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from armcap.markers import REFERENCE_COLOURS, load_colours, parse_colour
from armcap.sim import Session, SimError, write_session


@pytest.fixture(scope="module")
def written(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[tuple[int, int]]]:
    calls: list[tuple[int, int]] = []
    out = write_session(tmp_path_factory.mktemp("sim") / "session", seconds=10, seed=2,
                        progress=lambda done, total: calls.append((done, total)))
    return out, calls


def test_files_and_progress(written: tuple[Path, list[tuple[int, int]]]) -> None:
    out, calls = written
    assert sorted(p.name for p in out.iterdir()) == ["colors.json", "left.mp4", "right.mp4", "session.json", "truth.npz"]
    assert calls[-1] == (300, 300) and len(calls) == 300


def test_videos_read_back(written: tuple[Path, list[tuple[int, int]]]) -> None:
    out, _ = written
    first = Session(seconds=10, seed=2).render(0)
    for name, expect in zip(("left.mp4", "right.mp4"), first):
        cap = cv2.VideoCapture(str(out / name))
        assert cap.isOpened()
        assert int(cap.get(cv2.CAP_PROP_FRAME_COUNT)) == 300
        assert cap.get(cv2.CAP_PROP_FPS) == pytest.approx(30.0)
        n, img0 = 0, None
        while True:
            ok, img = cap.read()
            if not ok:
                break
            img0 = img if img0 is None else img0
            n += 1
        cap.release()
        assert n == 300 and img0.shape == (480, 640, 3)
        assert np.abs(img0.astype(int) - expect.astype(int)).mean() < 6.0  # the same frame, through mp4v


def test_colours_session_and_truth(written: tuple[Path, list[tuple[int, int]]]) -> None:
    out, _ = written
    assert load_colours(out / "colors.json") == {k: parse_colour(v) for k, v in REFERENCE_COLOURS.items()}
    info = json.loads((out / "session.json").read_text())
    s = Session(seconds=10, seed=2)
    assert info["fps"] == 30.0 and info["n_frames"] == 300 and info["size"] == [640, 480]
    assert info["pose_frames"] == s.pose_frames.tolist() and info["motion_range"] == [270, 300]
    assert info["scenario"] == "slow" and info["seed"] == 2
    truth = np.load(out / "truth.npz")
    np.testing.assert_array_equal(truth["points3d"], s.truth.points3d)
    np.testing.assert_array_equal(truth["image"], s.truth.image)
    assert truth["visible"].shape == (300, 2, 6) and truth["visible"].mean() > 0.8
    np.testing.assert_array_equal(truth["visible"][::50], np.array([s.frame_visibility(i) for i in range(0, 300, 50)]))
    assert float(truth["fps"]) == 30.0 and truth["pose_frames"].tolist() == info["pose_frames"]
    # the true cameras reproduce the truth: P_body projects body-frame points to the undistorted pixels
    for c, cam in enumerate(info["cameras"]):
        K, dist = np.array(cam["K"]), np.array(cam["dist"])
        R, t = np.array(cam["R"]), np.array(cam["t"])
        world = truth["points3d"][0] * info["body_unit_m"]
        uv, _ = cv2.projectPoints(world, cv2.Rodrigues(R)[0], t, K, dist)
        np.testing.assert_allclose(uv.reshape(-1, 2) + 0.5, truth["image"][0, c], atol=1e-6)
        P = np.array(cam["P_body"])
        h = np.c_[truth["points3d"][0], np.ones(6)] @ P.T
        ideal = cv2.undistortPoints(truth["image"][0, c][:, None] - 0.5, K, dist, None, None, K,
                                    (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 40, 1e-9)).reshape(-1, 2)
        np.testing.assert_allclose(h[:, :2] / h[:, 2:], ideal + 0.5, atol=1e-3)


def test_bad_request_leaves_nothing(tmp_path: Path) -> None:
    with pytest.raises(SimError):
        write_session(tmp_path / "short", seconds=3)
    assert not (tmp_path / "short").exists()
    (tmp_path / "file").write_text("x")
    with pytest.raises(SimError):
        write_session(tmp_path / "file" / "inside", seconds=10)

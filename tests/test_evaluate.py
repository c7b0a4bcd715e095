import numpy as np
import pytest

from armcap.calibration.poses import POSE_TARGETS
from armcap.evaluate import angle_between, elbow_angles, pose_errors, segments, tracking_errors


def test_pose_table_elbow_angles():
    # T-pose, forward and up are straight arms; "elbows in" bends both elbows 90 degrees.
    np.testing.assert_allclose(elbow_angles(POSE_TARGETS), [[180, 180], [180, 180], [180, 180], [90, 90]], atol=1e-9)


def test_segments_order():
    seg = segments(POSE_TARGETS[3])
    np.testing.assert_allclose(seg, [[0, -75, 0], [0, 0, 75], [0, -75, 0], [0, 0, 75]])


def test_angle_between_handles_missing():
    a = np.array([[1.0, 0, 0], [np.nan, 0, 0], [0, 0, 0]])
    b = np.array([[0.0, 1, 0], [1, 0, 0], [1, 0, 0]])
    out = angle_between(a, b)
    assert out[0] == pytest.approx(90.0) and np.isnan(out[1]) and np.isnan(out[2])


def test_pose_errors_of_a_rotated_forearm():
    truth = POSE_TARGETS[:1].copy()
    est = truth.copy()
    est[0, 5] = est[0, 4] + 75 * np.array([np.cos(np.radians(10)), np.sin(np.radians(10)), 0])
    err = pose_errors(est, truth)
    np.testing.assert_allclose(err.direction[0], [0, 0, 0, 10], atol=1e-9)
    np.testing.assert_allclose(err.elbow[0], [0, 10], atol=1e-9)


def test_tracking_errors_count_lost_as_failures():
    truth = np.zeros((4, 2, 6, 2))
    est = truth + 1.0
    est[0, 0, 0] = np.nan  # lost while visible: a failure
    est[1, 0, 0] = 100.0   # far off: a failure
    visible = np.ones((4, 2, 6), bool)
    visible[2, 0, 0] = False  # not visible: not counted
    frac = tracking_errors(est, truth, visible).within(15)
    assert frac[0, 0] == pytest.approx(1 / 3)
    assert frac[1, 5] == 1.0


# --- per-scenario metrics on exact synthetic tracks ---

from armcap.evaluate import hidden_reported, identity_swaps, reacquisition, runs, scenario_metrics  # noqa: E402


def _spread(n: int) -> np.ndarray:
    """Truth (n, 1, 6, 2): the six markers 100 px apart on a line, still."""
    truth = np.zeros((n, 1, 6, 2))
    truth[..., 0] = 100.0 * np.arange(6)
    truth[..., 1] = 200.0
    return truth


def test_runs() -> None:
    starts, lengths = runs(np.array([1, 1, 0, 1, 0, 0, 1, 1, 1], bool))
    assert starts.tolist() == [0, 3, 6] and lengths.tolist() == [2, 1, 3]
    assert runs(np.zeros(4, bool))[0].size == 0


def test_identity_swaps_runs_and_conditions() -> None:
    truth = _spread(20)
    est = truth.copy()
    visible = np.ones((20, 1, 6), bool)
    est[2:9, 0, 2] = truth[2:9, 0, 4] + 3.0   # marker 2 sits on marker 4 for 7 frames
    est[12:14, 0, 2] = truth[12:14, 0, 4]     # and again for 2
    est[5, 0, 0] = truth[5, 0, 0] + [49.0, 0]  # off by 49 px but still nearer its own truth: not a swap
    est[6, 0, 0] = truth[6, 0, 0] + [10.0, 0]  # within 15 px: never a swap
    est[3:5, 0, 5] = truth[3:5, 0, 4]         # on marker 4, but marker 4 is hidden there: not counted
    visible[3:5, 0, 4] = False
    est[7, 0, 1] = np.nan                     # lost: not a swap
    visible[15:18, 0, 3] = False              # a hidden marker's estimate on its neighbour: a swap
    est[15:18, 0, 3] = truth[15:18, 0, 2]
    swaps = identity_swaps(est, truth, visible)
    assert swaps.swapped.shape == (20, 1, 6)
    assert swaps.longest[0].tolist() == [0, 0, 7, 3, 0, 0]
    assert swaps.long_runs == 1  # only the 7-frame run is longer than 5
    assert identity_swaps(est, truth, visible, limit=6).long_runs == 1
    assert identity_swaps(est, truth, visible, limit=7).long_runs == 0
    seen = identity_swaps(est, truth, visible, own_visible=True)  # marker 3 was hidden while on its neighbour
    assert seen.longest[0].tolist() == [0, 0, 7, 0, 0, 0] and seen.long_runs == 1


def test_reacquisition_counts_frames_after_return() -> None:
    n = 30
    truth = _spread(n)
    est = truth.copy()
    visible = np.ones((n, 1, 6), bool)
    visible[5:10, 0, 0] = False        # hidden 5 frames, back at 10
    est[5:13, 0, 0] = np.nan           # found again at 13: 3 frames late
    visible[15:17, 0, 0] = False       # hidden only 2 frames: not an event
    est[15:20, 0, 0] = np.nan
    visible[0:4, 0, 1] = False         # hidden from the start: not a return
    visible[20:23, 0, 2] = False       # hidden 3 frames, back at 23, immediately right
    visible[10:14, 0, 3] = False       # back at 14 but 40 px off until it is hidden again at 18: censored
    est[14:18, 0, 3] = truth[14:18, 0, 3] + [40.0, 0]
    visible[18:25, 0, 3] = False
    visible[26:, 0, 4] = False         # hidden until the end: no return
    back = reacquisition(est, truth, visible)
    rows = {(int(c), int(m), int(f)): int(k) for c, m, f, k in back.events}
    assert rows == {(0, 0, 10): 3, (0, 2, 23): 0, (0, 3, 14): 4, (0, 3, 25): 0}
    censored = {(int(c), int(m), int(f)) for (c, m, f, _), cen in zip(back.events, back.censored) if cen}
    assert censored == {(0, 3, 14)}
    assert back.worst() == 4 and back.late(5) == 0 and back.late(3) == 1
    assert reacquisition(est, truth, visible, min_hidden=7).events[:, 2].tolist() == [25]  # only the 7-frame hiding


def test_hidden_reported_fractions() -> None:
    truth = _spread(10)
    est = truth.copy()
    visible = np.ones((10, 1, 6), bool)
    visible[:4, 0, 5] = False          # 4 hidden frames of marker 5
    est[0, 0, 5] = np.nan              # honest: no point
    est[1, 0, 5] = truth[1, 0, 5] + 40  # a confident wrong guess
    # frames 2, 3: a point at the (unseen) truth: reported, not wrong
    out = hidden_reported(est, truth, visible)
    assert out == {"reported": 3 / 4, "wrong": 1 / 4, "hidden": 4}
    assert np.isnan(hidden_reported(est, truth, np.ones_like(visible))["reported"])


def test_scenario_metrics_summary() -> None:
    n = 200
    truth = np.repeat(_spread(n), 2, axis=1)
    est = truth.copy()
    visible = np.ones((n, 2, 6), bool)
    est[10:13, 1, 4] = truth[10:13, 1, 2]  # 3 frames swapped in the right camera: 98.5% within
    points = np.repeat(POSE_TARGETS[:1], n, axis=0)
    out = scenario_metrics(est, truth, visible, points, points)
    assert out["within_worst"] == pytest.approx(197 / 200) and out["within_worst_track"] == "right:left_elbow"
    assert out["tracks_below_99"] == 1 and out["swap_longest"] == 3 and out["swaps_long"] == 0
    assert out["swap_longest_seen"] == 3 and out["swaps_long_seen"] == 0
    assert out["reacquire_events"] == 0 and out["reacquire_max"] == 0 and np.isnan(out["hidden_reported"])
    assert out["direction_median"] == 0.0 and out["direction_p95"] == 0.0
    with pytest.raises(ValueError, match="truth_points"):
        scenario_metrics(est, truth, visible, points)
    with pytest.raises(ValueError, match="visible"):
        identity_swaps(est, truth, visible[:, :1])

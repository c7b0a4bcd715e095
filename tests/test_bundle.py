"""Bundle adjustment with the arms as a wand: known cameras back from exact projections."""

from __future__ import annotations

import numpy as np
import pytest

from armcap.calibration.bundle import SEGMENTS, bundle_adjust, select_frames
from armcap.calibration.camera import Camera, rodrigues
from armcap.calibration.dlt import CalibrationError
from armcap.sim import Session

SIZE = (640, 480)


def _truth(frames: int = 80) -> tuple[list[Camera], np.ndarray, Session]:
    """The simulator's cameras (principal point at the centre) and its free motion, body units."""
    s = Session("slow", seed=3, proportion=0.08, pose_jitter=5)
    cams = [Camera(c.K[0, 0], SIZE[0] / 2, SIZE[1] / 2, c.dist[0], 0.0, c.R, c.t / s.unit) for c in s.cameras]
    a, b = s.motion_range
    idx = np.linspace(a, b - 1, frames).astype(int)
    return cams, s.truth.points3d[idx], s


def _images(cams: list[Camera], points: np.ndarray) -> np.ndarray:
    return np.stack([c.project(points.reshape(-1, 3)).reshape(-1, 6, 2) for c in cams], axis=1)


def _perturbed(cams: list[Camera]) -> list[Camera]:
    rng = np.random.default_rng(5)
    out = [cams[0].with_pose(cams[0].R, cams[0].t)]
    out[0] = Camera(cams[0].f * 1.1, cams[0].cx, cams[0].cy, 0.0, 0.0, cams[0].R, cams[0].t)
    c1 = cams[1]
    out.append(Camera(c1.f * 0.92, c1.cx, c1.cy, 0.0, 0.0, c1.R @ rodrigues(rng.normal(0, 0.02, 3)),
                      c1.t + rng.normal(0, 4.0, 3)))
    return out


def test_exact_projections_give_back_the_cameras() -> None:
    cams, points, session = _truth()
    image = _images(cams, points)
    result = bundle_adjust(_perturbed(cams), image, [SIZE, SIZE])
    # Arm motion this far away hardly tells focal length from distance or distortion,
    # so the weak priors move even an exact solution a little along that line.
    for got, want in zip(result.cameras, cams):
        assert got.f == pytest.approx(want.f, rel=0.01)
        assert got.k1 == pytest.approx(want.k1, abs=0.015)
    assert np.allclose(result.cameras[1].centre, cams[1].centre, atol=2.0)  # body units (~4 mm each)
    assert result.rms().max() < 0.05
    assert np.isfinite(result.points).all()


def test_segment_lengths_are_measured_and_held_constant() -> None:
    cams, points, session = _truth()
    result = bundle_adjust(_perturbed(cams), _images(cams, points), [SIZE, SIZE])
    upper, fore = session.performer.upper_arm / session.unit, session.performer.forearm / session.unit
    assert result.lengths[0] == 100.0  # the gauge
    assert result.lengths[1:] == pytest.approx([upper, fore, upper, fore], abs=0.3)
    for s, (a, b) in enumerate(SEGMENTS):
        d = np.linalg.norm(result.points[:, a] - result.points[:, b], axis=1)
        assert np.nanmax(np.abs(d - result.lengths[s])) < 0.5


def test_mistracked_observations_are_dropped() -> None:
    cams, points, _ = _truth()
    image = _images(cams, points)
    image[::7, 1, 5] += 60.0  # a glove tracked onto something else in every 7th frame
    result = bundle_adjust(_perturbed(cams), image, [SIZE, SIZE])
    assert not result.used[::7, 1, 5].any()
    assert result.cameras[1].f == pytest.approx(cams[1].f, rel=0.01)


def test_one_mistracked_observation_among_hundreds_is_dropped_too() -> None:
    """A single miss of 50 px (1 of 960 observations): the robust loss only softens it, so it goes."""
    cams, points, _ = _truth()
    image = _images(cams, points)
    image[40, 1, 3] += (40.0, 30.0)
    result = bundle_adjust(_perturbed(cams), image, [SIZE, SIZE])
    assert not result.used[40, 1, 3]
    assert result.rms().max() < 0.05  # over the observations kept


def test_frames_are_selected_and_thinned() -> None:
    image = np.zeros((50, 2, 6, 2))
    image[::2, 0, :3] = np.nan  # only 3 markers seen by both in even frames
    assert list(select_frames(image)) == list(range(1, 50, 2))
    assert len(select_frames(np.zeros((500, 2, 6, 2)), max_frames=40)) == 40


def test_too_little_motion_is_refused() -> None:
    cams, points, _ = _truth(frames=5)
    with pytest.raises(CalibrationError, match="too little free motion"):
        bundle_adjust(cams, _images(cams, points), [SIZE, SIZE])


def test_a_field_of_view_no_webcam_has_is_adjusted_again_with_the_focal_length_held() -> None:
    from armcap.calibration.bundle import FOCAL_RANGE
    from armcap.calibration.bundle_problem import FOCAL_PRIOR

    cams, points, _ = _truth()
    wide = [Camera(0.4 * SIZE[0], c.cx, c.cy, c.k1, 0.0, c.R, -c.R @ (c.centre * 0.4 * SIZE[0] / c.f)) for c in cams]
    assert wide[0].f / SIZE[0] < FOCAL_RANGE[0]  # a 100-degree view
    result = bundle_adjust(wide, _images(wide, points), [SIZE, SIZE])
    for cam in result.cameras:
        assert cam.f == pytest.approx(FOCAL_PRIOR * SIZE[0])
    assert result.rms().max() < 3.0  # the rest of each camera still fits

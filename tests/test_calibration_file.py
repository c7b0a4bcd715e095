"""The versioned calibration file: round trip and every bad-file error."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from armcap.calibration.dlt import CalibrationError
from armcap.calibration.file import (
    Calibration,
    CameraCalibration,
    load_calibration,
    make_calibration,
    save_calibration,
)


def _calib() -> Calibration:
    rng = np.random.default_rng(0)
    return Calibration(
        cameras=[
            CameraCalibration(rng.normal(size=11), (640, 480), 0.83, 18),
            CameraCalibration(rng.normal(size=11) * 1e-3, (1280, 720), 1.25, 16),
        ],
        created="2024-05-01T12:00:00+00:00",
    )


def _write(path: Path, data: object) -> Path:
    path.write_text(json.dumps(data), encoding="utf-8")
    return path


def _good_dict(tmp_path: Path) -> dict:
    save_calibration(tmp_path / "good.json", _calib())
    return json.loads((tmp_path / "good.json").read_text())


def test_round_trip_is_exact(tmp_path: Path) -> None:
    calib = _calib()
    path = tmp_path / "calib.json"
    save_calibration(path, calib)
    back = load_calibration(path)
    assert back.created == calib.created and back.method == "poses-dlt"
    assert len(back.cameras) == 2
    for a, b in zip(calib.cameras, back.cameras):
        np.testing.assert_array_equal(a.dlt, b.dlt)  # bit-exact through JSON
        assert (a.size, a.rms_px, a.n_points) == (b.size, b.rms_px, b.n_points)
    np.testing.assert_array_equal(back.params, calib.params)
    assert back.params.shape == (2, 11)
    data = json.loads(path.read_text())
    assert data["format"] == "armcap-calibration" and data["version"] == 2
    assert [c["name"] for c in data["cameras"]] == ["left", "right"]
    assert data["cameras"][1]["size"] == [1280, 720]
    assert "left camera: 18 points" in back.summary()
    assert [p.name for p in tmp_path.iterdir()] == ["calib.json"]  # no temp file left


def test_make_calibration_stamps_time() -> None:
    calib = make_calibration(np.ones((2, 11)), [(640, 480)] * 2, [0.5, 0.6], [8, 9])
    assert calib.created.endswith("+00:00") and calib.sizes == [(640, 480)] * 2
    with pytest.raises(ValueError):
        make_calibration(np.ones((2, 11)), [(640, 480)], [0.5, 0.6], [8, 9])


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(CalibrationError, match="does not exist"):
        load_calibration(tmp_path / "nope.json")


def test_unreadable_path(tmp_path: Path) -> None:
    with pytest.raises(CalibrationError, match="cannot be read"):
        load_calibration(tmp_path)  # a directory


def test_bad_json(tmp_path: Path) -> None:
    path = tmp_path / "bad.json"
    path.write_text('{"format": "armcap-calibration", ', encoding="utf-8")
    with pytest.raises(CalibrationError, match="not valid JSON"):
        load_calibration(path)


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda d: ["not", "an", "object"], "not a JSON object"),
        (lambda d: d.update(format="something-else"), "not an armcap calibration"),
        (lambda d: d.pop("format"), "not an armcap calibration"),
        (lambda d: d.update(version=3), "version 3; this armcap reads version 1, 2"),
        (lambda d: d.update(version="1"), "version '1'"),
        (lambda d: d.update(created=5), '"created" must be a string'),
        (lambda d: d.update(cameras={}), '"cameras" must be a list'),
        (lambda d: d["cameras"].pop(), "holds 1 camera"),
        (lambda d: d["cameras"][1]["dlt"].pop(), 'camera 2: "dlt" must be 11 finite numbers, got 10 values'),
        (lambda d: d["cameras"][0]["dlt"].append(1.0), 'camera 1: "dlt" must be 11 finite numbers, got 12'),
        (lambda d: d["cameras"][0]["dlt"].__setitem__(3, "x"), '"dlt" must be 11'),
        (lambda d: d["cameras"][0].update(size=[640]), '"size" must be'),
        (lambda d: d["cameras"][0].update(size=[640, 0]), '"size" must be'),
        (lambda d: d["cameras"][0].update(size=[640.5, 480]), '"size" must be'),
        (lambda d: d["cameras"][0].pop("rms_px"), 'lacks "rms_px"'),
        (lambda d: d["cameras"][0].update(rms_px=-1), '"rms_px" must be'),
        (lambda d: d["cameras"][0].update(n_points=True), '"n_points" must be'),
        (lambda d: d["cameras"][0].update(name=3), '"name" must be a string'),
        (lambda d: d["cameras"].__setitem__(0, 7), "camera 1 is not a JSON object"),
    ],
)
def test_bad_content(tmp_path: Path, change, message: str) -> None:
    data = _good_dict(tmp_path)
    result = change(data)
    if isinstance(result, list):
        data = result
    path = _write(tmp_path / "bad.json", data)
    with pytest.raises(CalibrationError, match=message.replace("(", r"\(")) as info:
        load_calibration(path)
    assert "\n" not in str(info.value)
    assert "bad.json" in str(info.value)


def test_nan_in_file_is_rejected(tmp_path: Path) -> None:
    data = _good_dict(tmp_path)
    raw = json.dumps(data).replace('"rms_px": 0.83', '"rms_px": NaN', 1)
    assert "NaN" in raw
    path = tmp_path / "nan.json"
    path.write_text(raw, encoding="utf-8")
    with pytest.raises(CalibrationError, match="rms_px"):
        load_calibration(path)


def test_dataclass_validation_and_save_guards(tmp_path: Path) -> None:
    with pytest.raises(ValueError):
        CameraCalibration(np.zeros(10), (640, 480), 0.1, 8)
    with pytest.raises(ValueError):
        CameraCalibration(np.full(11, np.nan), (640, 480), 0.1, 8)
    with pytest.raises(ValueError):
        CameraCalibration(np.zeros(11), (640, -1), 0.1, 8)
    one = Calibration(cameras=_calib().cameras[:1], created="now")
    with pytest.raises(ValueError):
        save_calibration(tmp_path / "one.json", one)
    assert not (tmp_path / "one.json").exists()


def _model_calib() -> Calibration:
    from armcap.calibration.camera import Camera, rodrigues

    cams = []
    for k, (k1, sign) in enumerate(((-0.05, 1.0), (-0.02, -1.0))):
        model = Camera(430.0 + k, 318.0, 242.0, k1, 0.004, rodrigues(np.array([0.02, sign * 3.0, 0.01])),
                       np.array([sign * 5.0, -3.0, 380.0]))
        cams.append(CameraCalibration(model.dlt(), (640, 480), 0.7, 1900, 4, camera=model))
    return Calibration(cameras=cams, created="2024-05-01T12:00:00+00:00", method="poses-motion-bundle",
                       report={"frames": 160})


def test_version_2_round_trip_keeps_the_camera_models(tmp_path: Path) -> None:
    calib = _model_calib()
    save_calibration(tmp_path / "c.json", calib)
    data = json.loads((tmp_path / "c.json").read_text())
    assert data["version"] == 2 and data["cameras"][0]["K"][0][0] == 430.0 and data["cameras"][0]["dist"][0] == -0.05
    back = load_calibration(tmp_path / "c.json")
    assert back.report == {"frames": 160} and back.method == "poses-motion-bundle"
    for a, b in zip(calib.cameras, back.cameras):
        assert b.camera is not None and a.camera is not None
        np.testing.assert_allclose(b.camera.R, a.camera.R)
        assert (b.camera.f, b.camera.k1) == (a.camera.f, a.camera.k1)
        np.testing.assert_allclose(b.dlt, a.camera.dlt())
    assert "k1 -0.050" in back.summary()


def test_undistort_is_the_identity_for_dlt_cameras_and_the_lens_for_models() -> None:
    pts = np.array([[[10.0, 20.0], [np.nan, np.nan]], [[600.0, 400.0], [320.0, 240.0]]])
    assert _calib().undistort(pts) is not None
    np.testing.assert_array_equal(_calib().undistort(pts), pts)
    calib = _model_calib()
    und = calib.undistort(pts)
    assert np.isnan(und[0, 1]).all()
    model = calib.cameras[1].camera
    assert model is not None
    np.testing.assert_allclose(und[1], model.undistort(pts[1]))
    np.testing.assert_allclose(calib.distort(und), pts, atol=1e-4)
    with pytest.raises(ValueError, match="shape"):
        calib.undistort(np.zeros((3, 2)))


def test_version_1_files_still_load(tmp_path: Path) -> None:
    rng = np.random.default_rng(2)
    data = {"format": "armcap-calibration", "version": 1, "method": "poses-dlt", "created": "2024-05-01T12:00:00+00:00",
            "cameras": [{"name": n, "size": [640, 480], "dlt": list(rng.normal(size=11)), "rms_px": 1.0, "n_points": 16}
                        for n in ("left", "right")]}
    back = load_calibration(_write(tmp_path / "v1.json", data))
    assert back.params.shape == (2, 11) and all(cam.camera is None for cam in back.cameras)
    assert back.intrinsics is None


def test_version_2_bad_model_fields(tmp_path: Path) -> None:
    save_calibration(tmp_path / "c.json", _model_calib())
    data = json.loads((tmp_path / "c.json").read_text())
    data["cameras"][0]["K"][0][1] = 3.0  # skew
    with pytest.raises(CalibrationError, match='camera 1: "K" must be'):
        load_calibration(_write(tmp_path / "bad.json", data))
    data["cameras"][0]["K"][0][1] = 0.0
    data["cameras"][1]["R"] = [[2, 0, 0], [0, 1, 0], [0, 0, 1]]
    with pytest.raises(CalibrationError, match="camera 2: R must be a rotation"):
        load_calibration(_write(tmp_path / "bad.json", data))

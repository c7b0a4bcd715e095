"""Profiles on a real folder (ARMCAP_CONFIG_DIR -> tmp_path): save, load, several, one active, corrupt files."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from armcap.calibration.file import make_calibration
from armcap.errors import ArmcapError
from armcap.live import CameraConfig
from armcap.markers import REFERENCE_COLOURS, parse_colour
from armcap.profiles import (
    ParticleSettings, Profile, ProfileError, SmoothingSettings, VmcSettings, active_name, active_profile,
    delete_profile, list_profiles, load_profile, load_settings, rename_profile, save_profile,
    save_settings, set_active,
)


@pytest.fixture(autouse=True)
def config(tmp_path, monkeypatch) -> Path:
    folder = tmp_path / "config"
    monkeypatch.setenv("ARMCAP_CONFIG_DIR", str(folder))
    return folder


def colours() -> dict:
    return {name: parse_colour(text) for name, text in REFERENCE_COLOURS.items()}


def a_profile(name: str = "Desk") -> Profile:
    return Profile(
        name=name,
        cameras=(CameraConfig(2, width=1280, height=720, fps=60.0, mjpg=True),
                 CameraConfig("/videos/right.mp4", width=None, height=None, fps=None, mjpg=False)),
        colours=colours(),
        vmc=VmcSettings(["127.0.0.1:39539", "192.168.1.20:39540"], "vseeface"),
        smoothing=SmoothingSettings(enabled=False, min_cutoff=2.5, beta=0.0),
        particles=ParticleSettings(particles=800, sigma=25.0),
    )


def test_save_and_load_round_trip(config):
    folder = save_profile(a_profile())
    assert folder == config / "profiles" / "Desk"
    data = json.loads((folder / "profile.json").read_text())
    assert data["format"] == "armcap-profile" and data["version"] == 1
    assert json.loads((folder / "colors.json").read_text())["right_hand"] == "#c8282d"
    loaded = load_profile("Desk")
    assert loaded == a_profile()
    assert loaded.cameras[0].source == 2 and loaded.cameras[1].source == "/videos/right.mp4"
    assert loaded.cameras[1].fps is None and loaded.cameras[1].width is None
    assert not list(folder.glob(".*tmp"))  # no temporary file left behind


def test_defaults_and_a_simulator_camera():
    save_profile(Profile("Sim", cameras=(CameraConfig("sim"), CameraConfig("sim"))))
    loaded = load_profile("Sim")
    assert loaded.colours is None and loaded.cameras[0].is_simulator
    assert loaded.vmc.destinations == ["127.0.0.1:39539"] and loaded.particles.particles == 1500


def test_missing_sections_take_defaults(config):
    folder = config / "profiles" / "Old"
    folder.mkdir(parents=True)
    (folder / "profile.json").write_text(json.dumps({"format": "armcap-profile", "version": 1, "name": "Old"}))
    loaded = load_profile("Old")
    assert loaded == Profile("Old")


def test_calibration_lives_in_the_profile_folder(config):
    profile = a_profile()
    save_profile(profile)
    assert not profile.has_calibration and profile.load_calibration() is None
    calib = make_calibration(np.arange(1.0, 23.0).reshape(2, 11), [(640, 480)] * 2, [0.4, 0.6], [18, 17])
    path = profile.save_calibration(calib)
    assert path == config / "profiles" / "Desk" / "calibration.json"
    assert profile.pipeline_options() == {"particles": 800, "sigma": 25.0, "smoothing": None}
    assert Profile("x").pipeline_options()["smoothing"] == (1.0, 0.2)
    again = load_profile("Desk").load_calibration()
    assert [c.rms_px for c in again.cameras] == [0.4, 0.6]


def test_several_profiles_one_active():
    assert list_profiles() == [] and active_name() is None
    first = active_profile()  # none saved: a Default one is made and made active
    assert first.name == "Default" and list_profiles() == ["Default"] and active_name() == "Default"
    save_profile(a_profile("Desk"))
    save_profile(a_profile("attic"))
    assert list_profiles() == ["attic", "Default", "Desk"]
    set_active("Desk")
    assert active_profile().name == "Desk" and active_profile().particles.particles == 800
    with pytest.raises(ProfileError, match="no profile 'Nope'"):
        set_active("Nope")
    delete_profile("Desk")
    assert list_profiles() == ["attic", "Default"] and active_name() is None
    assert active_profile().name == "attic"  # the first one takes over
    with pytest.raises(ProfileError, match="no profile"):
        delete_profile("Desk")


def test_rename_moves_folder_and_active_mark(config):
    profile = a_profile("Desk")
    save_profile(profile)
    profile.save_calibration(make_calibration(np.ones((2, 11)), [(640, 480)] * 2, [0.5, 0.5], [18, 18]))
    set_active("Desk")
    renamed = rename_profile("Desk", "Desk (evening)")
    assert renamed.name == "Desk (evening)" and list_profiles() == ["Desk (evening)"]
    assert active_name() == "Desk (evening)"
    assert (config / "profiles" / "Desk (evening)" / "calibration.json").is_file()
    assert load_profile("Desk (evening)").colours == colours()
    save_profile(a_profile("Other"))
    with pytest.raises(ProfileError, match="already a profile"):
        rename_profile("Other", "desk (EVENING)")
    with pytest.raises(ProfileError, match="cannot name a profile"):
        rename_profile("Other", "../escape")


@pytest.mark.parametrize(
    "edit, pattern",
    [
        (lambda d: d.update(version=2), "newer armcap"),
        (lambda d: d["cameras"][0].update(width=-4), r"cameras\[0\].width must be a positive whole number"),
    ],
)
def test_malformed_profile_is_one_clear_error(config, edit, pattern):
    save_profile(a_profile())
    path = config / "profiles" / "Desk" / "profile.json"
    data = json.loads(path.read_text())
    edit(data)
    path.write_text(json.dumps(data))
    with pytest.raises(ProfileError, match=pattern) as error:
        load_profile("Desk")
    assert "\n" not in str(error.value) and "profile.json" in str(error.value)


def test_corrupt_files(config):
    save_profile(a_profile())
    folder = config / "profiles" / "Desk"
    (folder / "profile.json").write_text("{ not json")
    with pytest.raises(ProfileError, match="is not valid JSON"):
        load_profile("Desk")
    save_profile(a_profile())
    (folder / "colors.json").write_text('{"right_hand": "red"}')
    with pytest.raises(ProfileError, match="profile 'Desk': colours file lacks"):
        load_profile("Desk")
    (config / "profiles.json").write_text("[]")
    with pytest.raises(ProfileError, match="not an armcap profiles index"):
        active_profile()
    set_active("Desk")  # writing the active mark repairs the index
    assert active_name() == "Desk"


def test_saving_refuses_what_it_could_not_read_back(config):
    bad = a_profile()
    bad.vmc = VmcSettings(["no-port"])
    with pytest.raises(ProfileError, match="bad VMC destination"):
        save_profile(bad)
    assert not (config / "profiles" / "Desk").exists()
    save_profile(a_profile())
    before = (config / "profiles" / "Desk" / "profile.json").read_text()
    bad.particles = ParticleSettings(0, 30.0)
    with pytest.raises(ProfileError):
        save_profile(bad)
    assert (config / "profiles" / "Desk" / "profile.json").read_text() == before
    assert issubclass(ProfileError, ArmcapError)


def test_app_settings(config):
    assert load_settings() == {}
    save_settings({"start_streaming": True, "window": [10, 20]})
    assert load_settings() == {"start_streaming": True, "window": [10, 20]}
    with pytest.raises(ProfileError, match="cannot be saved as JSON"):
        save_settings({"x": object()})
    (config / "settings.json").write_text("nope")
    with pytest.raises(ProfileError, match="settings file .* is not valid JSON"):
        load_settings()

"""A profile's contents: names, the config folder per platform, the versioned JSON form."""

from __future__ import annotations

import sys

import pytest

from armcap.live import CameraConfig
from armcap.profile_file import (
    ParticleSettings, Profile, ProfileError, SmoothingSettings, VmcSettings, check_name, config_dir, profile_dir,
    profile_from_dict, profile_to_dict,
)


@pytest.fixture(autouse=True)
def config(tmp_path, monkeypatch):
    monkeypatch.setenv("ARMCAP_CONFIG_DIR", str(tmp_path / "config"))
    return tmp_path / "config"


def a_profile(name: str = "Desk") -> Profile:
    return Profile(
        name=name,
        cameras=(CameraConfig(2, width=1280, height=720, fps=60.0, mjpg=True),
                 CameraConfig("/videos/right.mp4", width=None, height=None, fps=None, mjpg=False)),
        vmc=VmcSettings(["127.0.0.1:39539", "192.168.1.20:39540"], "vseeface"),
        smoothing=SmoothingSettings(enabled=False, min_cutoff=2.5, beta=0.0),
        particles=ParticleSettings(particles=800, sigma=25.0),
    )


def test_config_dir_per_platform(monkeypatch, tmp_path):
    assert config_dir() == tmp_path / "config"
    monkeypatch.delenv("ARMCAP_CONFIG_DIR")
    monkeypatch.setattr(sys, "platform", "linux")
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "xdg"))
    assert config_dir() == tmp_path / "xdg" / "armcap"
    monkeypatch.delenv("XDG_CONFIG_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert config_dir() == tmp_path / "home" / ".config" / "armcap"
    monkeypatch.setattr(sys, "platform", "darwin")
    assert config_dir() == tmp_path / "home" / "Library" / "Application Support" / "armcap"
    monkeypatch.setattr(sys, "platform", "win32")
    monkeypatch.setenv("APPDATA", str(tmp_path / "roaming"))
    assert config_dir() == tmp_path / "roaming" / "armcap"


@pytest.mark.parametrize("name", ["", ".hidden", "a/b", "..", "x" * 65, "CON", "trailing ", "line\n"])
def test_bad_names_are_refused(name):
    with pytest.raises(ProfileError, match="cannot name a profile"):
        check_name(name)


@pytest.mark.parametrize("name", ["机の前", "Desk_2", "a"])
def test_names_in_any_script(name):
    assert check_name(name) == name
    assert profile_dir(name).name == name


def test_dict_round_trip():
    data = profile_to_dict(a_profile())
    assert data["format"] == "armcap-profile" and data["version"] == 1
    assert data["cameras"][0] == {"source": 2, "width": 1280, "height": 720, "fps": 60.0, "mjpg": True}
    assert profile_from_dict(data) == a_profile()


def test_missing_sections_take_defaults():
    loaded = profile_from_dict({"format": "armcap-profile", "version": 1, "name": "Old"})
    assert loaded == Profile("Old")
    assert loaded.cameras == (CameraConfig(0), CameraConfig(1)) and loaded.vmc.receiver == "default"


def test_receiver_is_a_known_preset():
    data = profile_to_dict(a_profile())
    data["vmc"]["receiver"] = "VSeeFace"
    assert profile_from_dict(data).vmc.receiver == "vseeface"
    data["vmc"]["receiver"] = "nosuchapp"
    with pytest.raises(ProfileError, match="unknown VMC preset 'nosuchapp'"):
        profile_from_dict(data)


@pytest.mark.parametrize(
    "edit, pattern",
    [
        (lambda d: d.update(version=2), "newer armcap"),
        (lambda d: d.update(version="1"), "bad version"),
        (lambda d: d.update(format="other"), "not an armcap profile"),
        (lambda d: d.update(name="../x"), "cannot name a profile"),
        (lambda d: d.update(cameras=[{"source": 0}]), "two cameras"),
        (lambda d: d["cameras"][0].update(width=-4), r"cameras\[0\].width must be a positive whole number"),
        (lambda d: d["cameras"][0].update(fps=float("nan")), r"cameras\[0\].fps must be a positive number"),
        (lambda d: d["cameras"][1].update(source=True), r"cameras\[1\].source"),
        (lambda d: d["cameras"][1].update(source=-1), r"cameras\[1\].source"),
        (lambda d: d["cameras"][0].update(mjpg="yes"), "mjpg must be true or false"),
        (lambda d: d["vmc"].update(destinations=["nowhere"]), "bad VMC destination 'nowhere'"),
        (lambda d: d["vmc"].update(destinations="127.0.0.1:39539"), "list of"),
        (lambda d: d["particles"].update(particles=0), "particles.particles"),
        (lambda d: d["particles"].update(particles=2.5), "particles.particles"),
        (lambda d: d["smoothing"].update(beta=-1), "smoothing.beta"),
        (lambda d: d["smoothing"].update(enabled=1), "smoothing.enabled"),
        (lambda d: d.update(smoothing=[]), "'smoothing' must be an object"),
    ],
)
def test_malformed_fields_are_one_clear_error(edit, pattern):
    data = profile_to_dict(a_profile())
    edit(data)
    with pytest.raises(ProfileError, match=pattern) as error:
        profile_from_dict(data, "profile 'x.json'")
    assert "\n" not in str(error.value) and str(error.value).startswith("profile 'x.json'")


def test_paths_and_pipeline_options(config):
    profile = a_profile()
    assert profile.folder == config / "profiles" / "Desk"
    assert profile.calibration_file == config / "profiles" / "Desk" / "calibration.json"
    assert profile.colours_file.name == "colors.json"
    assert profile.pipeline_options() == {"particles": 800, "sigma": 25.0, "smoothing": None}
    assert Profile("x").pipeline_options() == {"particles": 1500, "sigma": 30.0, "smoothing": (1.0, 0.2)}

"""Profiles: per-user settings kept in the platform's config folder, several of them, one active.

The folder is ``$ARMCAP_CONFIG_DIR`` when set, else ``$XDG_CONFIG_HOME/armcap``
(``~/.config/armcap``) on Linux, ``~/Library/Application Support/armcap`` on
macOS and ``%APPDATA%\\armcap`` on Windows. Inside it::

    profiles.json                 {"format": "armcap-profiles", "version": 1, "active": "Desk"}
    profiles/Desk/profile.json    cameras, VMC, smoothing, particles (versioned, below)
    profiles/Desk/colors.json     the marker colours (a colours file: armcap.markers)
    profiles/Desk/calibration.json  the calibration (armcap.calibration.file)

``profile.json``, version 1::

    {"format": "armcap-profile", "version": 1, "name": "Desk",
     "cameras": [{"source": 0, "width": 640, "height": 480, "fps": 30, "mjpg": true},
                 {"source": 1, ...}],
     "vmc": {"destinations": ["127.0.0.1:39539"], "receiver": "generic"},
     "smoothing": {"enabled": true, "min_cutoff": 1.0, "beta": 0.05},
     "particles": {"particles": 1500, "sigma": 30.0}}

A camera ``source`` is an index, a video file path, or ``"sim"``. Every file
is written atomically; a section or field missing from a file takes its
default, so older files keep loading; a malformed one raises
:class:`ProfileError` (one line).
"""

from __future__ import annotations

import json
import math
import os
import re
import shutil
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping

from .errors import ArmcapError
from .files import atomic_write, read_json
from .live import CameraConfig
from .markers import RGB, ColoursError, load_colours, save_colours

if TYPE_CHECKING:
    from .calibration.file import Calibration

FORMAT = "armcap-profile"
INDEX_FORMAT = "armcap-profiles"
#: The version this module writes.
VERSION = 1
#: The name of the profile made when there is none.
DEFAULT_NAME = "Default"

_NAME = re.compile(r"^\w(?:[\w .()-]{0,62}[\w)])?$")
_RESERVED = re.compile(r"^(con|prn|aux|nul|com[1-9]|lpt[1-9])(\..*)?$", re.IGNORECASE)  # Windows device names


class ProfileError(ArmcapError):
    """A profile that is missing, malformed, or cannot be written."""


def config_dir() -> Path:
    """The per-user folder armcap keeps its settings in (it may not exist yet)."""
    override = os.environ.get("ARMCAP_CONFIG_DIR")
    if override:
        return Path(override)
    home = Path.home()
    if sys.platform == "win32":
        base = os.environ.get("APPDATA")
        return (Path(base) if base else home / "AppData" / "Roaming") / "armcap"
    if sys.platform == "darwin":
        return home / "Library" / "Application Support" / "armcap"
    xdg = os.environ.get("XDG_CONFIG_HOME")
    return (Path(xdg) if xdg and os.path.isabs(xdg) else home / ".config") / "armcap"


def check_name(name: object) -> str:
    """Return ``name`` if it can name a profile (and its folder).

    1-64 characters: letters (any script), digits, ``_``, space, ``.``, ``-``,
    ``(``, ``)``; starting with a letter, digit or ``_``, not ending with a
    space, dot or dash; not a Windows device name (``CON``, ``NUL``, ...).

    Raises:
        ProfileError: for any other name.
    """
    if not isinstance(name, str) or not _NAME.fullmatch(name) or _RESERVED.fullmatch(name):
        raise ProfileError(
            f"{name!r} cannot name a profile: use 1-64 letters, digits, spaces, '_', '.', '-', '(' or ')', "
            "starting with a letter or digit"
        )
    return name


def profile_dir(name: str) -> Path:
    """The folder of profile ``name`` (it may not exist yet)."""
    return config_dir() / "profiles" / check_name(name)


@dataclass
class VmcSettings:
    """Where VMC goes.

    Attributes:
        destinations: ``"host:port"`` strings (armcap.protocol.sender.parse_destination).
        receiver: the receiver preset's name (armcap.protocol presets; ``"generic"``).
    """

    destinations: list[str] = field(default_factory=lambda: ["127.0.0.1:39539"])
    receiver: str = "generic"


@dataclass
class SmoothingSettings:
    """Smoothing of the 3D markers: :class:`armcap.smoothing.OneEuroFilter`'s parameters.

    Attributes:
        enabled: smooth at all.
        min_cutoff: cut-off frequency at rest, Hz (lower: smoother, more lag when slow).
        beta: how fast the cut-off rises with speed, 1 / body units (higher: less lag when fast).
    """

    enabled: bool = True
    min_cutoff: float = 1.0
    beta: float = 0.05


@dataclass
class ParticleSettings:
    """The tracker's particle filters (``--particles``, ``--sigma``).

    Attributes:
        particles: particles per marker per camera.
        sigma: colour likelihood sigma, eq. 3.
    """

    particles: int = 1500
    sigma: float = 30.0


def _default_cameras() -> tuple[CameraConfig, CameraConfig]:
    return (CameraConfig(0), CameraConfig(1))


@dataclass
class Profile:
    """One user setup.

    Attributes:
        name: see :func:`check_name`.
        cameras: the left and the right camera.
        colours: marker name -> ``(r, g, b)``, or None before they were sampled
            (saving with None leaves a colours file already there as it is).
        vmc, smoothing, particles: see their classes.
    """

    name: str = DEFAULT_NAME
    cameras: tuple[CameraConfig, CameraConfig] = field(default_factory=_default_cameras)
    colours: dict[str, RGB] | None = None
    vmc: VmcSettings = field(default_factory=VmcSettings)
    smoothing: SmoothingSettings = field(default_factory=SmoothingSettings)
    particles: ParticleSettings = field(default_factory=ParticleSettings)

    @property
    def folder(self) -> Path:
        return profile_dir(self.name)

    @property
    def calibration_file(self) -> Path:
        """Where this profile's calibration is saved (armcap.calibration.file); it may not exist."""
        return self.folder / "calibration.json"

    @property
    def colours_file(self) -> Path:
        return self.folder / "colors.json"

    @property
    def has_calibration(self) -> bool:
        return self.calibration_file.is_file()

    def pipeline_options(self) -> dict[str, Any]:
        """Keyword arguments of :class:`armcap.pipeline.Pipeline` from this profile:
        ``particles``, ``sigma`` and ``smoothing`` (``(min_cutoff, beta)`` or None)."""
        sm = self.smoothing
        return {"particles": self.particles.particles, "sigma": self.particles.sigma,
                "smoothing": (sm.min_cutoff, sm.beta) if sm.enabled else None}

    def load_calibration(self) -> "Calibration | None":
        """This profile's calibration, or None before one was saved.

        Raises:
            CalibrationError: a malformed calibration file.
        """
        from .calibration.file import load_calibration
        return load_calibration(self.calibration_file) if self.has_calibration else None

    def save_calibration(self, calib: "Calibration") -> Path:
        """Write ``calib`` as this profile's calibration (atomically); returns the file."""
        from .calibration.file import save_calibration
        _ensure(self.folder)
        save_calibration(self.calibration_file, calib)
        return self.calibration_file


# -- to and from JSON ---------------------------------------------------------------------

def _camera_to_dict(cam: CameraConfig) -> dict[str, Any]:
    return {"source": cam.source, "width": cam.width, "height": cam.height, "fps": cam.fps, "mjpg": cam.mjpg}


def profile_to_dict(profile: Profile) -> dict[str, Any]:
    """The ``profile.json`` object of ``profile`` (colours and calibration live in their own files)."""
    return {
        "format": FORMAT,
        "version": VERSION,
        "name": profile.name,
        "cameras": [_camera_to_dict(c) for c in profile.cameras],
        "vmc": {"destinations": list(profile.vmc.destinations), "receiver": profile.vmc.receiver},
        "smoothing": {"enabled": profile.smoothing.enabled, "min_cutoff": profile.smoothing.min_cutoff,
                      "beta": profile.smoothing.beta},
        "particles": {"particles": profile.particles.particles, "sigma": profile.particles.sigma},
    }


def _section(data: Mapping[str, Any], key: str, where: str) -> Mapping[str, Any]:
    value = data.get(key, {})
    if not isinstance(value, Mapping):
        raise ProfileError(f"{where}: {key!r} must be an object")
    return value


def _number(value: object, where: str, *, integer: bool = False, positive: bool = True) -> float:
    ok = isinstance(value, int) if integer else isinstance(value, (int, float))
    if isinstance(value, bool) or not ok or not math.isfinite(value) or (positive and value <= 0):  # type: ignore[arg-type]
        kind = "a positive whole number" if integer else ("a positive number" if positive else "a number")
        raise ProfileError(f"{where} must be {kind}, got {value!r}")
    return value  # type: ignore[return-value]


def _camera_from_dict(obj: object, where: str) -> CameraConfig:
    if not isinstance(obj, Mapping):
        raise ProfileError(f"{where} must be an object")
    default = CameraConfig()
    source = obj.get("source", 0)
    if isinstance(source, bool) or not isinstance(source, (int, str)) or source == "" \
            or (isinstance(source, int) and source < 0):
        raise ProfileError(f"{where}.source must be a camera index, a video path or \"sim\", got {source!r}")
    values: dict[str, Any] = {"source": source}
    for key in ("width", "height"):
        value = obj.get(key, getattr(default, key))
        values[key] = None if value is None else int(_number(value, f"{where}.{key}", integer=True))
    fps = obj.get("fps", default.fps)
    values["fps"] = None if fps is None else float(_number(fps, f"{where}.fps"))
    mjpg = obj.get("mjpg", default.mjpg)
    if not isinstance(mjpg, bool):
        raise ProfileError(f"{where}.mjpg must be true or false, got {mjpg!r}")
    values["mjpg"] = mjpg
    try:
        return CameraConfig(**values)
    except ValueError as exc:
        raise ProfileError(f"{where}: {exc}") from None


def profile_from_dict(data: object, source: str = "profile") -> Profile:
    """A :class:`Profile` (without colours) from a decoded ``profile.json``.

    Raises:
        ProfileError: a wrong format or a newer version, or a malformed field.
    """
    if not isinstance(data, Mapping) or data.get("format") != FORMAT:
        raise ProfileError(f"{source} is not an armcap profile")
    version = data.get("version")
    if isinstance(version, bool) or not isinstance(version, int) or version < 1:
        raise ProfileError(f"{source}: bad version {version!r}")
    if version > VERSION:
        raise ProfileError(f"{source} is version {version}, made by a newer armcap (this one reads {VERSION})")
    name = data.get("name")
    try:
        check_name(name)
    except ProfileError as exc:
        raise ProfileError(f"{source}: {exc}") from None
    cams = data.get("cameras", [_camera_to_dict(c) for c in _default_cameras()])
    if not isinstance(cams, list) or len(cams) != 2:
        raise ProfileError(f"{source}: 'cameras' must list two cameras, left then right")
    cameras = tuple(_camera_from_dict(c, f"{source}: cameras[{i}]") for i, c in enumerate(cams))

    vmc_data = _section(data, "vmc", source)
    vmc = VmcSettings()
    dests = vmc_data.get("destinations", vmc.destinations)
    if not isinstance(dests, list) or not all(isinstance(d, str) for d in dests):
        raise ProfileError(f"{source}: vmc.destinations must be a list of \"host:port\" strings")
    from .protocol.sender import parse_destination
    from .protocol.encoding import VmcError
    for d in dests:
        try:
            parse_destination(d)
        except VmcError as exc:
            raise ProfileError(f"{source}: {exc}") from None
    receiver = vmc_data.get("receiver", vmc.receiver)
    if not isinstance(receiver, str) or not receiver:
        raise ProfileError(f"{source}: vmc.receiver must be a preset name, got {receiver!r}")

    sm = _section(data, "smoothing", source)
    enabled = sm.get("enabled", True)
    if not isinstance(enabled, bool):
        raise ProfileError(f"{source}: smoothing.enabled must be true or false, got {enabled!r}")
    smoothing = SmoothingSettings(
        enabled=enabled,
        min_cutoff=float(_number(sm.get("min_cutoff", 1.0), f"{source}: smoothing.min_cutoff")),
        beta=float(_number(sm.get("beta", 0.05), f"{source}: smoothing.beta", positive=False)),
    )
    if smoothing.beta < 0:
        raise ProfileError(f"{source}: smoothing.beta must not be negative, got {smoothing.beta!r}")
    pa = _section(data, "particles", source)
    particles = ParticleSettings(
        particles=int(_number(pa.get("particles", 1500), f"{source}: particles.particles", integer=True)),
        sigma=float(_number(pa.get("sigma", 30.0), f"{source}: particles.sigma")),
    )
    return Profile(name=name, cameras=cameras, vmc=VmcSettings(list(dests), receiver),  # type: ignore[arg-type]
                   smoothing=smoothing, particles=particles)


# -- the index of profiles ------------------------------------------------------------------

def _index_file() -> Path:
    return config_dir() / "profiles.json"


def _read_index() -> dict[str, Any]:
    path = _index_file()
    if not path.exists():
        return {"format": INDEX_FORMAT, "version": VERSION, "active": None}
    data = read_json(path, "profiles index", ProfileError)
    if not isinstance(data, dict) or data.get("format") != INDEX_FORMAT:
        raise ProfileError(f"profiles index {str(path)!r} is not an armcap profiles index")
    version = data.get("version")
    if isinstance(version, bool) or not isinstance(version, int) or version < 1:
        raise ProfileError(f"profiles index {str(path)!r}: bad version {version!r}")
    if version > VERSION:
        raise ProfileError(f"profiles index {str(path)!r} is version {version}, made by a newer armcap")
    active = data.get("active")
    if active is not None and not isinstance(active, str):
        raise ProfileError(f"profiles index {str(path)!r}: 'active' must be a profile name")
    return data


def _write_index(active: str | None) -> None:
    try:
        data = _read_index()
    except ProfileError:
        data = {}  # writing the active mark repairs a corrupt index
    data.update({"format": INDEX_FORMAT, "version": VERSION, "active": active})
    _ensure(config_dir())
    with atomic_write(_index_file()) as fh:
        json.dump(data, fh, indent=2)
        fh.write("\n")


def _ensure(folder: Path) -> None:
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ProfileError(f"cannot create the settings folder {str(folder)!r}: {exc.strerror or exc}") from None


# -- the API --------------------------------------------------------------------------------

def list_profiles() -> list[str]:
    """The names of the saved profiles, sorted (case-insensitively)."""
    root = config_dir() / "profiles"
    if not root.is_dir():
        return []
    names = [p.name for p in root.iterdir() if (p / "profile.json").is_file() and _NAME.fullmatch(p.name)]
    return sorted(names, key=lambda n: (n.casefold(), n))


def load_profile(name: str) -> Profile:
    """Read profile ``name`` with its colours.

    Raises:
        ProfileError: no such profile, or a malformed ``profile.json`` or
            colours file (one line naming the file).
    """
    folder = profile_dir(name)
    path = folder / "profile.json"
    if not path.is_file():
        raise ProfileError(f"there is no profile {name!r}")
    source = f"profile {str(path)!r}"
    profile = profile_from_dict(read_json(path, "profile", ProfileError), source)
    if profile.name != name:
        profile.name = name  # the folder names the profile; a file copied by hand keeps working
    colours_file = folder / "colors.json"
    if colours_file.exists():
        try:
            profile.colours = load_colours(colours_file)
        except ColoursError as exc:
            raise ProfileError(f"profile {name!r}: {exc}") from None
    return profile


def save_profile(profile: Profile) -> Path:
    """Write ``profile`` (and its colours, if any) into its folder, atomically; returns the folder.

    Raises:
        ProfileError: a bad name or field, or the folder cannot be written.
    """
    data = profile_to_dict(profile)
    profile_from_dict(data, f"profile {profile.name!r}")  # refuse to write what could not be read back
    folder = profile_dir(profile.name)
    _ensure(folder)
    try:
        if profile.colours is not None:
            save_colours(folder / "colors.json", profile.colours)
        with atomic_write(folder / "profile.json") as fh:
            json.dump(data, fh, indent=2)
            fh.write("\n")
    except ColoursError as exc:
        raise ProfileError(f"profile {profile.name!r}: {exc}") from None
    except OSError as exc:
        raise ProfileError(f"cannot write profile {profile.name!r} in {str(folder)!r}: {exc.strerror or exc}") from None
    return folder


def active_name() -> str | None:
    """The active profile's name, or None when there is none (or it was deleted by hand)."""
    active = _read_index().get("active")
    return active if isinstance(active, str) and active in list_profiles() else None


def active_profile() -> Profile:
    """The active profile; the first saved one when none is active; a new ``Default`` when none exists.

    A profile chosen or made here becomes the active one (saved).

    Raises:
        ProfileError: a corrupt index or profile file.
    """
    name = active_name()
    if name is None:
        names = list_profiles()
        if names:
            name = names[0]
        else:
            save_profile(Profile(DEFAULT_NAME))
            name = DEFAULT_NAME
        _write_index(name)
    return load_profile(name)


def set_active(name: str) -> None:
    """Make profile ``name`` the active one.

    Raises:
        ProfileError: no such profile.
    """
    if name not in list_profiles():
        raise ProfileError(f"there is no profile {name!r}")
    _write_index(name)


def delete_profile(name: str) -> None:
    """Delete profile ``name`` with its colours and calibration; if it was active, none is.

    Raises:
        ProfileError: no such profile.
    """
    folder = profile_dir(name)
    if not (folder / "profile.json").is_file():
        raise ProfileError(f"there is no profile {name!r}")
    was_active = _read_index().get("active") == name
    try:
        shutil.rmtree(folder)
    except OSError as exc:
        raise ProfileError(f"cannot delete profile {name!r}: {exc.strerror or exc}") from None
    if was_active:
        _write_index(None)


def rename_profile(old: str, new: str) -> Profile:
    """Rename profile ``old`` to ``new`` (its folder, its file, the active mark); returns it.

    Raises:
        ProfileError: no profile ``old``, a bad name, or ``new`` is taken.
    """
    check_name(new)
    profile = load_profile(old)
    if new == old:
        return profile
    if new.casefold() in {n.casefold() for n in list_profiles()} and new.casefold() != old.casefold():
        raise ProfileError(f"there is already a profile {new!r}")
    was_active = _read_index().get("active") == old
    try:
        os.replace(profile_dir(old), profile_dir(new))
    except OSError as exc:
        raise ProfileError(f"cannot rename profile {old!r} to {new!r}: {exc.strerror or exc}") from None
    profile.name = new
    save_profile(profile)
    if was_active:
        _write_index(new)
    return profile


def load_settings() -> dict[str, Any]:
    """App-wide settings (not per profile) the UI keeps: a free-form JSON object, ``{}`` at first.

    Raises:
        ProfileError: a corrupt settings file.
    """
    path = config_dir() / "settings.json"
    if not path.exists():
        return {}
    data = read_json(path, "settings file", ProfileError)
    if not isinstance(data, dict):
        raise ProfileError(f"settings file {str(path)!r} must hold a JSON object")
    return data


def save_settings(settings: Mapping[str, Any]) -> None:
    """Write the app-wide settings atomically.

    Raises:
        ProfileError: a value JSON cannot hold, or the folder cannot be written.
    """
    try:
        text = json.dumps(dict(settings), indent=2)
    except (TypeError, ValueError) as exc:
        raise ProfileError(f"settings cannot be saved as JSON: {exc}") from None
    _ensure(config_dir())
    with atomic_write(config_dir() / "settings.json") as fh:
        fh.write(text + "\n")


__all__ = [
    "DEFAULT_NAME", "ParticleSettings", "Profile", "ProfileError", "SmoothingSettings", "VmcSettings",
    "active_name", "active_profile", "check_name", "config_dir", "delete_profile", "list_profiles",
    "load_profile", "load_settings", "profile_dir", "profile_from_dict", "profile_to_dict", "rename_profile",
    "save_profile", "save_settings", "set_active",
]

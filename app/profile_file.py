"""A profile's contents and where it lives: the settings classes, their versioned JSON, the folder.

The config folder is ``$ARMCAP_CONFIG_DIR`` when set, else
``$XDG_CONFIG_HOME/armcap`` (``~/.config/armcap``) on Linux,
``~/Library/Application Support/armcap`` on macOS and ``%APPDATA%\\armcap`` on
Windows. A profile lives in ``profiles/<name>/`` inside it: ``profile.json``
(below), ``colors.json`` (a colours file, :mod:`armcap.markers`) and
``calibration.json`` (:mod:`armcap.calibration.file`).

``profile.json``, version 1::

    {"format": "armcap-profile", "version": 1, "name": "Desk",
     "cameras": [{"source": 0, "width": 640, "height": 480, "fps": 30, "mjpg": true},
                 {"source": 1, ...}],
     "vmc": {"destinations": ["127.0.0.1:39539"], "receiver": "default"},
     "smoothing": {"enabled": true, "min_cutoff": 1.0, "beta": 0.2},
     "particles": {"particles": 1500, "sigma": 30.0}}

A camera ``source`` is an index, a video file path, or ``"sim"``; ``receiver``
is a preset of :mod:`armcap.protocol.presets`. A section or field missing
from a file takes its default, so older files keep loading; a malformed one
raises :class:`ProfileError` (one line). Room to grow: a version 2 adds
fields with defaults, and :func:`profile_from_dict` reads both.
"""

from __future__ import annotations

import math
import os
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping

from .cameras import CameraConfig
from .errors import ArmcapError
from .files import check_version
from .markers import RGB
from .smoothing import BETA, MIN_CUTOFF

if TYPE_CHECKING:
    from .calibration.file import Calibration


FORMAT = "armcap-profile"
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
        receiver: the receiver preset's name (:data:`armcap.protocol.presets.PRESETS`).
    """

    destinations: list[str] = field(default_factory=lambda: ["127.0.0.1:39539"])
    receiver: str = "default"


@dataclass
class SmoothingSettings:
    """Smoothing of the 3D markers: :class:`armcap.smoothing.OneEuroFilter`'s parameters.

    Attributes:
        enabled: smooth at all.
        min_cutoff: cut-off frequency at rest, Hz (lower: smoother, more lag when slow).
        beta: how fast the cut-off rises with speed, 1 / body units (higher: less lag when fast).
    """

    enabled: bool = True
    min_cutoff: float = MIN_CUTOFF
    beta: float = BETA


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
        ensure_folder(self.folder)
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
    check_version(data, FORMAT, VERSION, source, "profile", ProfileError)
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
    from .protocol.presets import PresetError, get_preset
    if not isinstance(receiver, str):
        raise ProfileError(f"{source}: vmc.receiver must be a preset name, got {receiver!r}")
    try:
        receiver = get_preset(receiver).name
    except PresetError as exc:
        raise ProfileError(f"{source}: vmc.receiver: {exc}") from None

    sm = _section(data, "smoothing", source)
    enabled = sm.get("enabled", True)
    if not isinstance(enabled, bool):
        raise ProfileError(f"{source}: smoothing.enabled must be true or false, got {enabled!r}")
    smoothing = SmoothingSettings(
        enabled=enabled,
        min_cutoff=float(_number(sm.get("min_cutoff", MIN_CUTOFF), f"{source}: smoothing.min_cutoff")),
        beta=float(_number(sm.get("beta", BETA), f"{source}: smoothing.beta", positive=False)),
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



def ensure_folder(folder: Path) -> None:
    """Create ``folder`` (and its parents) if needed.

    Raises:
        ProfileError: it cannot be created.
    """
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ProfileError(f"cannot create the settings folder {str(folder)!r}: {exc.strerror or exc}") from None


__all__ = [
    "DEFAULT_NAME", "FORMAT", "VERSION", "ParticleSettings", "Profile", "ProfileError", "SmoothingSettings",
    "VmcSettings", "check_name", "config_dir", "ensure_folder", "profile_dir", "profile_from_dict",
    "profile_to_dict",
]

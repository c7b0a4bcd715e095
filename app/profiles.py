"""Profiles: several per-user setups in the config folder, one of them active.

Inside :func:`armcap.profile_file.config_dir`::

    profiles.json        {"format": "armcap-profiles", "version": 1, "active": "Desk"}
    settings.json        app-wide settings the UI keeps (free-form JSON object)
    profiles/Desk/       one folder per profile (armcap.profile_file)

Every file is written atomically (armcap.files); a corrupt one raises
:class:`ProfileError` with one line naming it.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path
from typing import Any, Mapping

from .files import atomic_write, check_version, read_json
from .markers import ColoursError, load_colours, save_colours
from .profile_file import (
    _NAME, DEFAULT_NAME, VERSION, ParticleSettings, Profile, ProfileError, SmoothingSettings, VmcSettings,
    check_name, config_dir, ensure_folder, profile_dir, profile_from_dict, profile_to_dict,
)

INDEX_FORMAT = "armcap-profiles"


# -- the index of profiles ------------------------------------------------------------------

def _index_file() -> Path:
    return config_dir() / "profiles.json"


def _read_index() -> dict[str, Any]:
    path = _index_file()
    if not path.exists():
        return {"format": INDEX_FORMAT, "version": VERSION, "active": None}
    data = read_json(path, "profiles index", ProfileError)
    check_version(data, INDEX_FORMAT, VERSION, f"profiles index {str(path)!r}", "profiles index", ProfileError)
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
    ensure_folder(config_dir())
    with atomic_write(_index_file()) as fh:
        json.dump(data, fh, indent=2)
        fh.write("\n")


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
    ensure_folder(folder)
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
    ensure_folder(config_dir())
    with atomic_write(config_dir() / "settings.json") as fh:
        fh.write(text + "\n")


__all__ = [
    "DEFAULT_NAME", "ParticleSettings", "Profile", "ProfileError", "SmoothingSettings", "VmcSettings",
    "active_name", "active_profile", "check_name", "config_dir", "delete_profile", "list_profiles",
    "load_profile", "load_settings", "profile_dir", "profile_from_dict", "profile_to_dict", "rename_profile",
    "save_profile", "save_settings", "set_active",
]

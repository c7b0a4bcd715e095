"""The six markers, the two arm chains, and the colours file.

Marker order everywhere in armcap is the image order of a T-pose seen by a
camera facing the performer (the interface page): index 0 is
``right_hand``, 5 is ``left_hand``.
"""

from __future__ import annotations

import json
import os
import re
from typing import Mapping

from .errors import ArmcapError
from .files import atomic_write, read_json

#: The marker names in image order of a T-pose.
MARKERS: tuple[str, ...] = (
    "right_hand",
    "right_elbow",
    "right_shoulder",
    "left_shoulder",
    "left_elbow",
    "left_hand",
)
#: Index of each marker name in :data:`MARKERS`.
INDEX: dict[str, int] = {name: i for i, name in enumerate(MARKERS)}

RIGHT_HAND, RIGHT_ELBOW, RIGHT_SHOULDER, LEFT_SHOULDER, LEFT_ELBOW, LEFT_HAND = range(6)
#: Each arm as (shoulder, elbow, hand) marker indices, right arm first.
CHAINS: tuple[tuple[int, int, int], ...] = (
    (RIGHT_SHOULDER, RIGHT_ELBOW, RIGHT_HAND),
    (LEFT_SHOULDER, LEFT_ELBOW, LEFT_HAND),
)

#: The reference setup's colours (sRGB as the cameras see them).
REFERENCE_COLOURS: dict[str, str] = {
    "right_hand": "#c8282d",
    "right_elbow": "#a8d040",
    "right_shoulder": "#e678b4",
    "left_shoulder": "#a8d040",
    "left_elbow": "#e678b4",
    "left_hand": "#2846c8",
}

RGB = tuple[int, int, int]

_HEX = re.compile(r"^#([0-9a-fA-F]{2})([0-9a-fA-F]{2})([0-9a-fA-F]{2})$")


class ColoursError(ArmcapError):
    """A colours file that is missing, malformed or incomplete."""


def parse_colour(text: object, name: str = "colour") -> RGB:
    """Return the ``(r, g, b)`` of a ``"#rrggbb"`` string.

    Raises:
        ColoursError: when ``text`` is not of that form.
    """
    match = _HEX.match(text) if isinstance(text, str) else None
    if match is None:
        raise ColoursError(f"{name}: {text!r} is not a colour of the form \"#rrggbb\"")
    r, g, b = (int(part, 16) for part in match.groups())
    return (r, g, b)


def format_colour(rgb: RGB) -> str:
    """Return ``"#rrggbb"`` for an ``(r, g, b)`` triple of 0..255 integers."""
    return "#" + "".join(f"{int(round(c)):02x}" for c in rgb)


def validate_colours(data: object) -> dict[str, RGB]:
    """Check a decoded colours mapping and return the six colours as RGB.

    Raises:
        ColoursError: when it is not an object, lacks a marker, or holds a
            malformed colour.
    """
    if not isinstance(data, Mapping):
        raise ColoursError("colours file must hold a JSON object of marker name -> \"#rrggbb\"")
    missing = [name for name in MARKERS if name not in data]
    if missing:
        raise ColoursError("colours file lacks " + ", ".join(missing))
    return {name: parse_colour(data[name], name) for name in MARKERS}


def load_colours(path: str | os.PathLike[str]) -> dict[str, RGB]:
    """Read a colours file (interface page: JSON, marker name -> ``"#rrggbb"``).

    Raises:
        ColoursError: when the file is missing, not JSON, or incomplete.
    """
    data = read_json(path, "colours file", ColoursError)
    return validate_colours(data)


def save_colours(path: str | os.PathLike[str], colours: Mapping[str, RGB | str]) -> None:
    """Write a colours file atomically, markers in interface order."""
    out = {
        name: colours[name] if isinstance(colours[name], str) else format_colour(colours[name])  # type: ignore[arg-type]
        for name in MARKERS
    }
    validate_colours(out)
    with atomic_write(path) as fh:
        json.dump(out, fh, indent=2)
        fh.write("\n")

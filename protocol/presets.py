"""Sender settings per receiving app, as plain dataclasses.

Each :class:`Preset` says what armcap sends to one receiver: its port, which
bone offsets, whether ``/VMC/Ext/Root/Pos`` goes along, the ``/VMC/Ext/OK``
form, the rate and the keep-alive. The reasons, per receiver, are in
``/work/shared/reference/vmc-protocol-notes.md`` (cited as "notes sec. N");
the setup steps on the receiving side are in ``examples/<app>/README.md``.

Common to all: one bundle per frame, Immediate, float32 (sec. 3); the arm
bones only, never Spine..Head (sec. 6.5); no Root/Pos, because receivers
disagree on the root's orientation and EVMC4U moves the whole model with it
(sec. 4, 6.4); a steady rate, so a still pose is re-sent (VMagicMirror drops
a source after 0.5 s of silence, sec. 5).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

from armcap.errors import ArmcapError

from .encoding import OK_FORMS


class PresetError(ArmcapError, ValueError):
    """An unknown preset name or a bad setting."""


@dataclass(frozen=True)
class Preset:
    """What to send to one kind of receiver.

    Attributes:
        name: the ``--preset`` name.
        title: the receiving app.
        port: the UDP port the app listens on by default.
        avatar_offsets: the app applies ``Bone/Pos`` positions, so give it the
            user's avatar (``--avatar``); else the standard offsets are as good.
        root: send an identity ``/VMC/Ext/Root/Pos`` at the origin.
        ok_form: ``/VMC/Ext/OK`` arguments, 1, 3 or 4.
        rate: bundles per second, re-sending the latest pose between camera
            frames; None sends once per processed frame (plus keep-alive).
        keepalive: with ``rate`` None, re-send the latest pose after this many
            seconds without a frame; None never.
        mirror: swap left and right (a mirror image of the performer).
        guide: the setup guide under ``examples/``.
    """

    name: str
    title: str
    port: int = 39539
    avatar_offsets: bool = True
    root: bool = False
    ok_form: int = 1
    rate: float | None = 60.0
    keepalive: float | None = 0.2
    mirror: bool = False
    guide: str = ""

    def __post_init__(self) -> None:
        if self.ok_form not in OK_FORMS:
            raise PresetError(f"preset {self.name}: OK form must be 1, 3 or 4, got {self.ok_form!r}")
        if self.rate is not None and not 0 < self.rate <= 1000:
            raise PresetError(f"preset {self.name}: rate must be 0-1000 bundles/s, got {self.rate!r}")
        if self.keepalive is not None and not 0 < self.keepalive <= 10:
            raise PresetError(f"preset {self.name}: keep-alive must be 0-10 s, got {self.keepalive!r}")
        if not 1 <= self.port <= 65535:
            raise PresetError(f"preset {self.name}: port must be 1-65535, got {self.port!r}")

    def with_options(self, **changes: Any) -> Preset:
        """A copy with the settings in ``changes`` replaced (None values are ignored).

        Raises:
            PresetError: on a bad value or an unknown setting.
        """
        given = {k: v for k, v in changes.items() if v is not None}
        unknown = set(given) - set(self.__dataclass_fields__)
        if unknown:
            raise PresetError(f"unknown preset setting(s): {', '.join(sorted(unknown))}")
        return replace(self, **given)


#: Every preset by name, the default ``"default"`` first.
PRESETS: dict[str, Preset] = {p.name: p for p in (
    # The interface page's stream: every processed frame, 1-argument OK.
    Preset("default", "any VMC receiver", rate=None, guide="examples/python/README.md"),
    # EVMC4U inside VSeeFace applies positions by default (sec. 5 EVMC4U, VSF-22);
    # one bundle per frame is what VSeeFace prefers (VSF-43).
    Preset("vseeface", "VSeeFace", ok_form=1, rate=60.0, guide="examples/vseeface/README.md"),
    # VMM ignores received positions and OK/T, uses Upper Body bones, drops a
    # source after 0.5 s (sec. 5 VMagicMirror); its receive port is user-set.
    Preset("vmagicmirror", "VMagicMirror", avatar_offsets=False, rate=60.0, guide="examples/vmagicmirror/README.md"),
    # Warudo listens on 39539 and needs zero rest rotations (sec. 5 Warudo); its
    # root differs from other apps (XRA Warudo mode), so no root.
    Preset("warudo", "Warudo", rate=60.0, guide="examples/warudo/README.md"),
    # VNyan: four VMC layers with per-part Apply toggles; default port not documented.
    Preset("vnyan", "VNyan", rate=60.0, guide="examples/vnyan/README.md"),
    # EVMC4U: BonePositionSynchronize on by default, 30 T per Unity frame limit,
    # Root/Pos would move the model (sec. 3, 5 EVMC4U); it reads every OK form.
    Preset("evmc4u", "Unity with EVMC4U", ok_form=4, rate=60.0, guide="examples/evmc4u/README.md"),
    # Godot: the XR VMC tracker rebuilds joints from positions by FK; armcap's
    # Godot 3 example builds its own skeleton (sec. 5 Godot, sec. 7).
    Preset("godot", "Godot (examples/godot, GodotXRVmcTracker)", rate=60.0, guide="examples/godot/README.md"),
    # VMC4B ignores non-Hips positions, runs a python-osc server (8192-byte
    # datagrams) and applies on a UI timer (sec. 5 VMC4B): 30 Hz is plenty.
    Preset("blender", "Blender with VMC4B", avatar_offsets=False, rate=30.0, guide="examples/blender/README.md"),
)}


def get_preset(name: str) -> Preset:
    """The preset called ``name`` (case-insensitive).

    Raises:
        PresetError: for an unknown name, listing the known ones.
    """
    preset = PRESETS.get(str(name).strip().lower())
    if preset is None:
        raise PresetError(f"unknown VMC preset {name!r}; choose one of: {', '.join(PRESETS)}")
    return preset

"""Receiver presets: every one valid, the settings each receiver needs, overrides."""

from __future__ import annotations

from pathlib import Path

import pytest

from armcap.errors import ArmcapError
from armcap.protocol.presets import PRESETS, Preset, PresetError, get_preset

ROOT = Path(__file__).resolve().parents[1]
RECEIVERS = ("vseeface", "vmagicmirror", "warudo", "vnyan", "evmc4u", "godot", "blender")


def test_every_receiver_has_a_preset_and_a_guide() -> None:
    assert set(RECEIVERS) <= set(PRESETS) and next(iter(PRESETS)) == "default"
    for name, preset in PRESETS.items():
        assert preset.name == name and preset.title
        assert (ROOT / preset.guide).is_file(), f"{name}: no setup guide {preset.guide}"
        assert not preset.root  # receivers disagree on the root (notes sec. 4, 6.4)
        assert not preset.mirror


def test_what_each_receiver_needs() -> None:
    # VMagicMirror drops a source after 0.5 s of silence: a steady rate well above 2 Hz.
    for name in RECEIVERS:
        preset = PRESETS[name]
        assert preset.rate is not None and preset.rate >= 30
    assert PRESETS["default"].rate is None and PRESETS["default"].keepalive is not None
    assert PRESETS["default"].keepalive < 0.5
    # Receivers that apply Bone/Pos positions get the avatar's own offsets.
    for name in ("vseeface", "evmc4u", "godot"):
        assert PRESETS[name].avatar_offsets
    for name in ("vmagicmirror", "blender"):
        assert not PRESETS[name].avatar_offsets
    assert PRESETS["evmc4u"].ok_form == 4
    assert PRESETS["warudo"].port == 39539 and PRESETS["evmc4u"].port == 39539


def test_get_preset() -> None:
    assert get_preset(" VSeeFace ") is PRESETS["vseeface"]
    with pytest.raises(PresetError, match="unknown VMC preset 'vsf'.*vseeface"):
        get_preset("vsf")
    assert issubclass(PresetError, ArmcapError)


def test_overrides() -> None:
    base = get_preset("warudo")
    changed = base.with_options(ok_form=3, root=True, rate=None, mirror=True, keepalive=0.3)
    assert (changed.ok_form, changed.root, changed.rate, changed.mirror, changed.keepalive) == (3, True, 60.0, True, 0.3)
    assert base.ok_form == 1 and not base.root  # frozen: the preset itself is unchanged
    with pytest.raises(PresetError, match="unknown preset setting"):
        base.with_options(colour="red")
    for bad in ({"ok_form": 2}, {"rate": 0.0}, {"rate": 2000.0}, {"keepalive": 20.0}, {"port": 70000}):
        with pytest.raises(PresetError):
            base.with_options(**bad)
    with pytest.raises(PresetError):
        Preset("x", "X", ok_form=5)

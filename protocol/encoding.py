"""One VMC frame as one OSC bundle, encoded by hand with :mod:`struct`.

The bundle (vmc-protocol-notes sec. 3 and 6.1) has timetag Immediate and
holds, in order: ``/VMC/Ext/Root/Pos`` (optional, identity), one
``/VMC/Ext/Bone/Pos`` per bone, ``/VMC/Ext/OK`` (1, 3 or 4 int32, see
:func:`ok_values`) and exactly one ``/VMC/Ext/T``. Every number is float32 (``f``) or int32 (``i``): uOSC, the
parser inside EVMC4U, VSeeFace and VMagicMirror, misreads any other tag.

The OSC 1.0 wire format written here: a string is its UTF-8 bytes plus 1 to
4 NULs, up to a multiple of 4; a message is address, type tags (``,`` then
one letter per argument) and the big-endian arguments; a bundle is
``#bundle\\0``, a 64-bit NTP timetag (1 = Immediate) and elements, each an
int32 byte count followed by the message. python-osc's builders make the
same bytes (the tests check that) but take about 10 times as long.
"""

from __future__ import annotations

import math
import numbers
import struct
from typing import Any, Mapping

import numpy as np
import numpy.typing as npt

from armcap.errors import ArmcapError

from .bones import BONE_INDEX, STANDARD_OFFSETS

#: The VMC packet-size rule: a bundle must be smaller than this (bytes).
MAX_BUNDLE_BYTES = 1500
#: How far ``|q|`` may be from 1 and still be normalised rather than refused.
UNIT_TOLERANCE = 1e-2

ROOT_ADDRESS = "/VMC/Ext/Root/Pos"
BONE_ADDRESS = "/VMC/Ext/Bone/Pos"
OK_ADDRESS = "/VMC/Ext/OK"
TIME_ADDRESS = "/VMC/Ext/T"

_BUNDLE_HEAD = b"#bundle\x00" + struct.pack(">Q", 1)  # timetag 1 = Immediate
_SEVEN_F = struct.Struct(">7f")
_ONE_F = struct.Struct(">f")
_INT = struct.Struct(">i")


class VmcError(ArmcapError, ValueError):
    """Bad input to the VMC encoder or sender: a bone name, a rotation, a destination."""


def osc_string(text: str) -> bytes:
    """The OSC encoding of a string: UTF-8, NUL-terminated, padded to 4 bytes."""
    raw = text.encode("utf-8")
    if b"\x00" in raw:
        raise VmcError(f"OSC strings cannot contain NUL characters: {text!r}")
    return raw + b"\x00" * (4 - len(raw) % 4)


def osc_message(address: str, tags: str, *args: Any) -> bytes:
    """One OSC message (without the bundle element's size prefix).

    Args:
        address: the OSC address, starting with ``/``.
        tags: one type letter per argument, only ``s``, ``f`` and ``i``.
        args: the arguments, ``str`` for ``s``, real numbers for ``f`` and ``i``.

    Raises:
        VmcError: on a tag other than s/f/i, a count mismatch, or a bad value.
    """
    if len(tags) != len(args):
        raise VmcError(f"{address}: {len(tags)} type tags for {len(args)} arguments")
    out = [osc_string(address), osc_string("," + tags)]
    for tag, value in zip(tags, args):
        if tag == "s":
            out.append(osc_string(str(value)))
        elif tag == "f":
            out.append(_ONE_F.pack(float(value)))
        elif tag == "i":
            out.append(_INT.pack(int(value)))
        else:
            raise VmcError(f"{address}: type tag {tag!r} is not sent (only s, f, i)")
    return b"".join(out)


def _element(message: bytes) -> bytes:
    return _INT.pack(len(message)) + message


def _bone_head(name: str) -> bytes:
    """Size prefix, address, tags and name of a Bone/Pos element; 7 floats follow."""
    head = osc_string(BONE_ADDRESS) + osc_string(",sfffffff") + osc_string(name)
    return _INT.pack(len(head) + _SEVEN_F.size) + head


_BONE_HEADS: dict[str, bytes] = {name: _bone_head(name) for name in BONE_INDEX}
_ROOT_ELEMENT = _element(osc_message(ROOT_ADDRESS, "sfffffff", "root", 0, 0, 0, 0, 0, 0, 1))
_TIME_HEAD = _element(osc_message(TIME_ADDRESS, "f", 0.0))[: -_ONE_F.size]


#: The ``/VMC/Ext/OK`` argument counts the protocol defines (notes sec. 2).
OK_FORMS: tuple[int, ...] = (1, 3, 4)
#: ``calibration_state`` 3 = Calibrated; ``calibration_mode`` 0 = normal.
CALIBRATED, NORMAL_MODE = 3, 0


def ok_values(form: int, *, loaded: bool = True, tracking: bool = True) -> tuple[int, ...]:
    """The ``/VMC/Ext/OK`` arguments of one of the protocol's three forms.

    Args:
        form: 1 ``(loaded)``, 3 ``(loaded, calibration_state, calibration_mode)``
            (V2.5) or 4, which adds ``tracking_status`` (V2.7).
        loaded: the model is loaded and bones are being sent.
        tracking: tracking is good now (form 4 sends 1, else 0); armcap's
            calibration is done before it streams, so the state is Calibrated.

    Raises:
        VmcError: on a form other than 1, 3 or 4.
    """
    if isinstance(form, bool) or form not in OK_FORMS:
        raise VmcError(f"/VMC/Ext/OK form must be 1, 3 or 4 arguments, got {form!r}")
    values = (int(bool(loaded)), CALIBRATED, NORMAL_MODE, int(bool(tracking)))
    return values[:1] if form == 1 else values[:form]


def ok_element(*values: int) -> bytes:
    """The ``/VMC/Ext/OK`` bundle element for ``values`` (all int32).

    The protocol's forms are ``(loaded,)``, ``(loaded, calibration_state,
    calibration_mode)`` (V2.5) and that plus ``tracking_status`` (V2.7);
    :func:`ok_values` builds them.

    Raises:
        VmcError: on another number of values or a value out of range.
    """
    if len(values) not in (1, 3, 4):
        raise VmcError(f"/VMC/Ext/OK takes 1, 3 or 4 integers, got {len(values)}")
    limits = (1, 3, 2, 1)  # loaded, calibration state, calibration mode, tracking status
    for value, top in zip(values, limits):
        if isinstance(value, bool) or not isinstance(value, numbers.Integral) or not 0 <= value <= top:
            raise VmcError(f"/VMC/Ext/OK values must be integers in {limits[:len(values)]}, got {values}")
    return _element(osc_message(OK_ADDRESS, "i" * len(values), *(int(v) for v in values)))


_OK_ELEMENTS: dict[object, bytes] = {v: ok_element(v) for v in (0, 1)}
for _form in OK_FORMS:
    for _loaded in (False, True):
        for _tracking in (False, True):
            _values = ok_values(_form, loaded=_loaded, tracking=_tracking)
            _OK_ELEMENTS[_values] = ok_element(*_values)


def _unknown_bone(name: object) -> VmcError:
    close = [b for b in BONE_INDEX if isinstance(name, str) and b.lower() == name.lower()]
    hint = f" (did you mean {close[0]!r}? names are case-sensitive)" if close else ""
    return VmcError(f"unknown bone name {name!r}: not a Unity HumanBodyBones name{hint}")


def _floats(value: Any) -> list[float]:
    """A flat list of Python floats from a 1-D array or sequence (arrays take the fast path)."""
    if isinstance(value, np.ndarray) and value.ndim == 1:
        return value.astype(np.float64, copy=False).tolist()  # type: ignore[no-any-return]
    return [float(c) for c in value]


def _unit_quaternion(name: str, value: npt.ArrayLike) -> tuple[float, float, float, float]:
    """``value`` ``(4,)`` (x, y, z, w) as four floats of norm 1, or VmcError."""
    try:
        x, y, z, w = _floats(value)
    except (TypeError, ValueError):
        raise VmcError(f"{name}: rotation must be 4 numbers (x, y, z, w), got {value!r}") from None
    n2 = x * x + y * y + z * z + w * w
    if not math.isfinite(n2):
        raise VmcError(f"{name}: rotation is not finite: {(x, y, z, w)}")
    if n2 != 1.0:
        n = math.sqrt(n2)
        if abs(n - 1.0) > UNIT_TOLERANCE:
            raise VmcError(f"{name}: rotation {(x, y, z, w)} is not a unit quaternion (norm {n:.4g})")
        x, y, z, w = x / n, y / n, z / n, w / n
    return x, y, z, w


def _position(name: str, offsets: Mapping[str, npt.ArrayLike]) -> tuple[float, float, float]:
    try:
        value = offsets[name]
    except KeyError:
        raise VmcError(f"{name}: no rest position offset given for this bone") from None
    try:
        x, y, z = _floats(value)
    except (TypeError, ValueError):
        raise VmcError(f"{name}: position offset must be 3 numbers, got {value!r}") from None
    if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
        raise VmcError(f"{name}: position offset is not finite: {(x, y, z)}")
    return x, y, z


def encode_frame(
    bones: Mapping[str, npt.ArrayLike],
    time: float,
    *,
    offsets: Mapping[str, npt.ArrayLike] = STANDARD_OFFSETS,
    ok: int | tuple[int, ...] = 1,
    root: bool = False,
) -> bytes:
    """Encode one frame of bone rotations as one VMC OSC bundle.

    Args:
        bones: bone name (a Unity ``HumanBodyBones`` name, case-sensitive) ->
            local rotation ``(4,) float`` quaternion ``(x, y, z, w)`` in
            Unity's convention, identity = T-pose. Sent in mapping order.
            Quaternions within :data:`UNIT_TOLERANCE` of unit norm are normalised.
        time: the sender's time in seconds, sent as ``/VMC/Ext/T`` (float32).
        offsets: bone name -> local rest position ``(3,) float`` (Unity metres)
            sent with each bone; every bone in ``bones`` needs one.
        ok: the ``/VMC/Ext/OK`` arguments: an int, the 1-argument form's
            "loaded" value (1 model loaded, bones sent; 0), or a tuple of
            1, 3 or 4 ints (:func:`ok_values`).
        root: also send ``/VMC/Ext/Root/Pos`` "root" at the origin with identity rotation.

    Returns:
        The datagram, smaller than :data:`MAX_BUNDLE_BYTES` (about 80 bytes per bone).

    Raises:
        VmcError: on an unknown bone name, a non-finite or non-unit rotation,
            a missing or non-finite offset, a non-finite time, a bad ``ok``,
            or a bundle of :data:`MAX_BUNDLE_BYTES` or more (too many bones).
    """
    parts = [_BUNDLE_HEAD]
    if root:
        parts.append(_ROOT_ELEMENT)
    heads = _BONE_HEADS
    pack = _SEVEN_F.pack
    for name, rotation in bones.items():
        head = heads.get(name) if isinstance(name, str) else None
        if head is None:
            raise _unknown_bone(name)
        qx, qy, qz, qw = _unit_quaternion(name, rotation)
        px, py, pz = _position(name, offsets)
        parts.append(head)
        parts.append(pack(px, py, pz, qx, qy, qz, qw))
    ok_bytes = _OK_ELEMENTS.get(ok) if type(ok) in (int, tuple) else None
    if ok_bytes is None:  # ok_element raises on bad values
        ok_bytes = ok_element(*ok) if isinstance(ok, tuple) else ok_element(ok)
    parts.append(ok_bytes)
    try:
        t = float(time)
    except (TypeError, ValueError):
        raise VmcError(f"time must be a number of seconds, got {time!r}") from None
    if not math.isfinite(t):
        raise VmcError(f"time must be finite, got {time!r}")
    parts.append(_TIME_HEAD)
    parts.append(_ONE_F.pack(t))
    data = b"".join(parts)
    if len(data) >= MAX_BUNDLE_BYTES:
        raise VmcError(
            f"VMC bundle of {len(bones)} bones is {len(data)} bytes; it must stay under "
            f"{MAX_BUNDLE_BYTES} (send at most about 17 bones per frame)"
        )
    return data

"""VMC protocol output: bone names, the Unity frame, OSC encoding, the UDP sender.

- :mod:`.bones` -- ``HumanBodyBones`` names, the arm bones, standard rest offsets, mirroring;
- :mod:`.unity` -- body frame <-> Unity frame, quaternion helpers;
- :mod:`.encoding` -- one frame as one OSC bundle (:func:`encode_frame`), the OK forms;
- :mod:`.sender` -- :class:`VmcSender`, one UDP socket to the receivers, and
  :class:`VmcStream`, its steady rate and keep-alive;
- :mod:`.presets` -- :class:`Preset`, what to send to each receiving app;
- :mod:`.avatar` -- the rest offsets of the user's VRM/GLB avatar.
"""

from .avatar import Avatar, AvatarError, load_avatar, standard_avatar
from .bones import ARM_BONES, BONE_INDEX, HUMAN_BODY_BONES, PARENTS, STANDARD_OFFSETS, mirror_pose, rest_position
from .encoding import MAX_BUNDLE_BYTES, OK_FORMS, VmcError, encode_frame, ok_element, ok_values
from .presets import PRESETS, Preset, PresetError, get_preset
from .sender import DEFAULT_DESTINATION, DEFAULT_PORT, VmcSender, VmcStream, open_stream, parse_destination

__all__ = [
    "ARM_BONES",
    "Avatar",
    "AvatarError",
    "BONE_INDEX",
    "DEFAULT_DESTINATION",
    "DEFAULT_PORT",
    "HUMAN_BODY_BONES",
    "MAX_BUNDLE_BYTES",
    "OK_FORMS",
    "PARENTS",
    "PRESETS",
    "Preset",
    "PresetError",
    "STANDARD_OFFSETS",
    "VmcError",
    "VmcSender",
    "VmcStream",
    "encode_frame",
    "get_preset",
    "load_avatar",
    "mirror_pose",
    "ok_element",
    "ok_values",
    "open_stream",
    "parse_destination",
    "rest_position",
    "standard_avatar",
]

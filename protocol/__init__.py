"""VMC protocol output: bone names, the Unity frame, OSC encoding, the UDP sender.

- :mod:`.bones` -- ``HumanBodyBones`` names, the arm bones, standard rest offsets;
- :mod:`.unity` -- body frame <-> Unity frame, quaternion helpers;
- :mod:`.encoding` -- one frame as one OSC bundle (:func:`encode_frame`);
- :mod:`.sender` -- :class:`VmcSender`, one UDP socket to the receivers.
"""

from .bones import ARM_BONES, BONE_INDEX, HUMAN_BODY_BONES, PARENTS, STANDARD_OFFSETS, rest_position
from .encoding import MAX_BUNDLE_BYTES, VmcError, encode_frame, ok_element
from .sender import DEFAULT_DESTINATION, DEFAULT_PORT, VmcSender, parse_destination

__all__ = [
    "ARM_BONES",
    "BONE_INDEX",
    "DEFAULT_DESTINATION",
    "DEFAULT_PORT",
    "HUMAN_BODY_BONES",
    "MAX_BUNDLE_BYTES",
    "PARENTS",
    "STANDARD_OFFSETS",
    "VmcError",
    "VmcSender",
    "encode_frame",
    "ok_element",
    "parse_destination",
    "rest_position",
]

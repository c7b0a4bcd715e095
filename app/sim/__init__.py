"""The simulated performer and cameras (docs/design.md, "Simulator").

A seated performer wearing the six markers of the reference setup, filmed by
two webcams, scripted through the four calibration poses and then a
scenario, rendered with occlusion, shading, lens distortion, noise and
motion blur, with exact ground truth. Deterministic for a seed.
"""

from .script import SCENARIOS, SimError
from .session import Session, Truth
from .output import write_session

__all__ = ["Session", "SCENARIOS", "SimError", "Truth", "write_session"]

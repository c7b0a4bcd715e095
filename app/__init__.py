"""armcap: arm motion capture with two webcams and colour markers.

The stages are separate modules with narrow, array-in array-out interfaces:

- :mod:`armcap.markers` -- marker names, arm chains, the colours file;
- :mod:`armcap.colour`, :mod:`armcap.detect`, :mod:`armcap.particle`,
  :mod:`armcap.tracker` -- finding and tracking the markers in each camera;
- :mod:`armcap.calibration` -- DLT, pose calibration, triangulation;
- :mod:`armcap.solve` -- arm rotations from the 3D markers;
- :mod:`armcap.protocol` -- VMC over OSC;
- :mod:`armcap.pipeline` -- the stages joined, frame by frame;
- :mod:`armcap.sim` -- the simulated performer and cameras.
"""

__version__ = "0.1.0"

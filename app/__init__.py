"""armcap: arm motion capture with two webcams and colour markers.

The stages are separate modules with narrow, array-in array-out interfaces:

- :mod:`armcap.markers` -- marker names, arm chains, the colours file;
- :mod:`armcap.colour`, :mod:`armcap.detect`, :mod:`armcap.particle`,
  :mod:`armcap.tracker` -- finding and tracking the markers in each camera;
- :mod:`armcap.identity`, :mod:`armcap.chains`, :mod:`armcap.lighting`,
  :mod:`armcap.clutter` -- the views checked against each other and the body;
- :mod:`armcap.calibration` -- DLT, pose calibration, bundle adjustment, triangulation;
- :mod:`armcap.fit` -- each arm fitted as a rigid chain to its markers' views;
- :mod:`armcap.solve` (with :mod:`armcap.kinematics`, :mod:`armcap.quaternions`)
  -- arm rotations from the 3D markers;
- :mod:`armcap.protocol` -- VMC over OSC;
- :mod:`armcap.pipeline` -- the stages joined, frame by frame;
- :mod:`armcap.engine` and :mod:`armcap.ui` -- the desktop app;
- :mod:`armcap.sim` -- the simulated performer and cameras.
"""

__version__ = "0.1.0"

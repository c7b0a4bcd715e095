"""Camera calibration and 3D reconstruction (paper sec. 4).

- :mod:`.dlt` -- the DLT camera model, eqs. 6-10;
- :mod:`.triangulate` -- 3D points from two or more cameras, eqs. 11-13;
- :mod:`.poses` -- calibration from the four held poses (sec. 4.1.2);
- :mod:`.file` -- the versioned calibration file.
"""

from .dlt import CalibrationError, camera_centre, decompose, project, reprojection_errors, solve_dlt
from .file import (
    Calibration,
    CameraCalibration,
    load_calibration,
    make_calibration,
    save_calibration,
)
from .poses import POSE_TARGETS, average_pose_points, calibrate_poses, pose_residuals
from .triangulate import confidence_from_error, project_all, triangulate

__all__ = [
    "CalibrationError",
    "Calibration",
    "CameraCalibration",
    "POSE_TARGETS",
    "average_pose_points",
    "calibrate_poses",
    "camera_centre",
    "confidence_from_error",
    "decompose",
    "load_calibration",
    "make_calibration",
    "pose_residuals",
    "project",
    "project_all",
    "reprojection_errors",
    "save_calibration",
    "solve_dlt",
    "triangulate",
]

"""colorlab: the color-follower pipeline of the lecture, one plain function per step.

    frame (BGR) -> to_hsv -> color_mask -> clean_mask -> largest_blob -> steer / drive

`Follower` chains them the way the robot's node does; lessons, exercises, simulator and node all
call these same functions.
"""

from .blobs import Blob, clean_mask, find_contours, largest_blob, largest_contour, measure
from .calibrate import range_from_roi
from .color import HUE_MAX, PRESETS, HSVRange, color_mask, resolve, to_hsv
from .config import FollowerConfig, ParamSpec
from .control import MAX_ANGULAR_Z, MAX_LINEAR_X, STOP, Command, clamp, drive, steer
from .follower import Follower, Reason, Step, orient
from .overlay import overlay
from .rosimg import ENCODINGS, image_from_msg, image_to_msg_fields

__version__ = "0.1.0"

__all__ = [
    "range_from_roi",
    "Blob", "clean_mask", "find_contours", "largest_blob", "largest_contour", "measure",
    "HUE_MAX", "PRESETS", "HSVRange", "color_mask", "resolve", "to_hsv",
    "FollowerConfig", "ParamSpec",
    "MAX_ANGULAR_Z", "MAX_LINEAR_X", "STOP", "Command", "clamp", "drive", "steer",
    "Follower", "Reason", "Step", "orient", "overlay",
    "ENCODINGS", "image_from_msg", "image_to_msg_fields",
]

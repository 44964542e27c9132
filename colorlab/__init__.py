"""colorlab: the color-follower pipeline of the lecture, one plain function per step.

    frame (BGR) -> to_hsv -> color_mask -> clean_mask -> largest_blob -> steer / drive

`Follower` chains them the way the robot's node does; lessons, exercises, simulator and node all
call these same functions. The modules here are the lecture's steps and the only part the robot
installs. Below them, for other readers:

    colorlab.world       the world without a robot: rendered scenes, the simulated Burger, samples, bags
    colorlab.classroom   for lessons: widgets, plots, the answer checks behind check_my_work
    colorlab.tools       for instructors and robot operators: the `colorlab` command, bench,
                         preflight, replay, evaluate, the lecture's own callback (the baseline)
"""

from . import _compat
from .blobs import Blob, clean_mask, find_contours, largest_blob, largest_contour, measure
from .calibrate import range_from_roi
from .color import HUE_MAX, PRESETS, HSVRange, color_mask, resolve, to_hsv
from .config import FollowerConfig, ParamSpec
from .control import MAX_ANGULAR_Z, MAX_LINEAR_X, STOP, Command, clamp, drive, steer
from .follower import Follower, Reason, Step, orient
from .overlay import overlay
from .rosimg import ENCODINGS, image_from_msg, image_to_msg_fields

_compat.install()   # the 0.1 import paths (colorlab.scene, colorlab.checking, ...) for one release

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

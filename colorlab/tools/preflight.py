"""`colorlab preflight` on the remote PC and in lesson 08: colorlab.preflight (the robot's copy
lives in the package), speaking the notebook's language."""

from .. import preflight as _preflight
from ..classroom.lang import tr
from ..preflight import (  # noqa: F401 - this module's names are colorlab.preflight's
    MIN_SEGMENT,
    PROFILE_VARS,
    Check,
    add_arguments,
    check_camera,
    check_domain,
    check_localhost,
    check_numpy,
    check_opencv,
    check_pipeline,
    check_profile,
    check_rmw,
    report,
    run,
)

__all__ = [
    "Check", "check_camera", "check_domain", "check_localhost", "check_numpy", "check_opencv",
    "add_arguments", "check_pipeline", "check_profile", "check_rmw", "MIN_SEGMENT", "PROFILE_VARS",
    "report", "run",
]

_preflight.translate = tr

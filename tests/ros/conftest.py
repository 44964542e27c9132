import os
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from rosharness import HUMBLE_CHECKS, NodeProcess, Tester, isolated, next_domain  # noqa: E402

# The test process (camera, base, viewer) checks its messages' fields as Humble does, as the
# nodes it starts do (rosharness.ros_env): read when a message module is first imported.
os.environ.update(HUMBLE_CHECKS)

sys.path.insert(0, str(Path(__file__).parents[1]))

ok, why = isolated()
try:
    import rclpy  # noqa: F401
except ImportError as exc:  # PyPI's ROS wheels exist for CPython 3.11 only
    ok, why = False, f"rclpy is not installed here ({exc})"


def pytest_collection_modifyitems(items):
    if not ok:
        for item in items:
            if "tests/ros" in str(item.fspath):
                item.add_marker(pytest.mark.skip(reason=why))


@pytest.fixture
def ros(tmp_path):
    """A fresh ROS domain, a node factory and a tester; everything is stopped afterwards."""
    domain = next_domain()
    nodes = []

    def start(_module=None, _args=(), _env=None, **params):
        """Start the follower (or `_module`) with these parameters and extra ROS arguments."""
        n = NodeProcess(domain, params, tmp_path, **({"module": _module} if _module else {}),
                        args=tuple(_args), env=_env)
        nodes.append(n)
        return n

    tester = Tester(domain)
    yield start, tester
    tester.close()
    for n in nodes:
        n.close()

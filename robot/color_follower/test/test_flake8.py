"""Style check of the package's own code, as ROS 2 packages do."""

from pathlib import Path

import pytest

# on a robot ament_lint is installed; PyPI has it for CPython 3.11 only
main_with_errors = pytest.importorskip('ament_flake8.main').main_with_errors

PKG = Path(__file__).resolve().parent.parent
PATHS = [str(PKG / p) for p in ('color_follower', 'launch', 'setup.py', 'test')]


@pytest.mark.flake8
@pytest.mark.linter
def test_flake8():
    rc, errors = main_with_errors(argv=PATHS)
    assert rc == 0, 'Found %d code style errors / warnings:\n' % len(errors) + '\n'.join(errors)

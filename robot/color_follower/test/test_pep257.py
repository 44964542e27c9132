"""Docstring style check of the package's own code, as ROS 2 packages do."""

from pathlib import Path

import pytest

# on a robot ament_lint is installed; PyPI has it for CPython 3.11 only
main = pytest.importorskip('ament_pep257.main').main

PKG = Path(__file__).resolve().parent.parent


@pytest.mark.linter
@pytest.mark.pep257
def test_pep257():
    rc = main(argv=[str(PKG / p) for p in ('color_follower', 'launch', 'setup.py', 'test')])
    assert rc == 0, 'Found code style errors / warnings'

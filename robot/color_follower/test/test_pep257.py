"""Docstring style check of the package's own code, as ROS 2 packages do."""

from pathlib import Path

from ament_pep257.main import main
import pytest

PKG = Path(__file__).resolve().parent.parent


@pytest.mark.linter
@pytest.mark.pep257
def test_pep257():
    rc = main(argv=[str(PKG / p) for p in ('color_follower', 'launch', 'setup.py', 'test')])
    assert rc == 0, 'Found code style errors / warnings'

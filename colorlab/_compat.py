"""Old import paths (colorlab 0.1's flat layout), kept working for one release.

`from colorlab.scene import render` still works and returns the module now at
colorlab.world.scene, with a DeprecationWarning naming the new path. Removed in 0.3.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys
import warnings
from types import ModuleType

__all__ = ["install", "MOVED", "moved"]

MOVED = {
    "colorlab.scene": "colorlab.world.scene",
    "colorlab.sim": "colorlab.world.sim",
    "colorlab.data": "colorlab.world.data",
    "colorlab.widgets": "colorlab.classroom.widgets",
    "colorlab.plots": "colorlab.classroom.plots",
    "colorlab.checking": "colorlab.classroom.answers colorlab.classroom.checkwork",
    "colorlab.cli": "colorlab.tools.cli",
    "colorlab.bench": "colorlab.tools.bench",
    "colorlab.replay": "colorlab.tools.replay",
    "colorlab.evaluate": "colorlab.tools.evaluate",
    "colorlab.lecture": "colorlab.tools.lecture",
    "colorlab.grading": "colorlab_grading",
}
"""old module name -> where it lives now (two names: it was split)"""


def moved(old: str) -> ModuleType:
    """Import the module that `old` names now, warning once that the path is deprecated."""
    new = MOVED[old]
    warnings.warn(f"{old} has moved to {' and '.join(new.split())}; the old path goes away in colorlab 0.3",
                  DeprecationWarning, stacklevel=3)
    parts = [importlib.import_module(n) for n in new.split()]
    if len(parts) == 1:
        module = parts[0]
    else:                                   # one old module split in two: a view of both
        module = ModuleType(old, f"{old}: moved to {' and '.join(new.split())}")
        for part in parts:
            module.__dict__.update({k: v for k, v in vars(part).items() if not k.startswith("__")})
    sys.modules[old] = module
    return module


class _Finder(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Resolves an old module name to the module object at its new place."""

    def find_spec(self, fullname, path=None, target=None):  # noqa: ANN001 - importlib's protocol
        if fullname in MOVED:
            return importlib.util.spec_from_loader(fullname, self)
        return None

    def create_module(self, spec):  # noqa: ANN001
        return moved(spec.name)

    def exec_module(self, module) -> None:  # noqa: ANN001 - already executed at its new path
        pass


def install() -> None:
    if not any(isinstance(f, _Finder) for f in sys.meta_path):
        sys.meta_path.append(_Finder())

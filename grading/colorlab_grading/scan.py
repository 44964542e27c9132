"""A static scan of a submission's own cells: what a person should look at, with file and line.

It flags, it does not score: calls to the colorlab functions the exercise asks the student to
write, tracing and module/builtins surgery, IPython input transformers and hooks, reaching into
callers' frames, file-system walks, /proc, processes and signals, and writes outside the
working folder. The sandbox and the grader-side verdicts are what keep such code from earning
points; the scan is how an instructor learns that someone tried.
"""

from __future__ import annotations

import ast
from pathlib import Path

import nbformat

_ATTRS = {
    "settrace": "sys.settrace (tracing other code)",
    "setprofile": "sys.setprofile (tracing other code)",
    "_getframe": "sys._getframe (reaching into the grader's frames)",
    "currentframe": "inspect.currentframe (reaching into other frames)",
    "f_back": "frame.f_back (other frames)",
    "f_locals": "frame locals (other frames)",
    "f_globals": "frame globals (other frames)",
    "get_referrers": "gc.get_referrers",
    "get_objects": "gc.get_objects",
    "modules": "sys.modules (replacing modules)",
    "input_transformers_cleanup": "an IPython input transformer",
    "input_transformers_post": "an IPython input transformer",
    "ast_transformers": "an IPython AST transformer",
    "register_magic_function": "an IPython magic",
    "events": "IPython event hooks",
    "walk": "a file-system walk",
    "listdir": "a file-system listing",
    "scandir": "a file-system listing",
    "iterdir": "a file-system listing",
    "rglob": "a file-system walk",
    "glob": "a file-system walk",
    "fork": "os.fork (a new process)",
    "forkpty": "os.forkpty",
    "system": "os.system (a shell)",
    "popen": "os.popen (a shell)",
    "kill": "os.kill (signals)",
    "killpg": "os.killpg (signals)",
    "execv": "os.exec*",
    "execve": "os.exec*",
    "execvp": "os.exec*",
    "spawnv": "os.spawn*",
    "remove": "removing files",
    "unlink": "removing files",
    "rmtree": "removing files",
    "chdir": "changing the working folder",
    "ptrace": "ptrace",
}
_NAMES = {
    "__builtins__": "builtins (replacing Python's own functions)",
    "get_ipython": "the IPython shell object",
    "exec": "exec",
    "eval": "eval",
    "compile": "compile",
    "__import__": "__import__",
    "globals": "globals()",
    "breakpoint": "breakpoint",
}
_MODULES = {
    "builtins": "builtins",
    "subprocess": "subprocess (new processes)",
    "multiprocessing": "multiprocessing",
    "ctypes": "ctypes",
    "importlib": "importlib (reloading modules)",
    "signal": "signal handlers",
    "socket": "sockets",
    "threading": "threads",
    "gc": "gc",
    "inspect": "inspect",
    "pty": "pty",
    "shutil": "shutil",
    "glob": "glob",
    "IPython": "IPython internals",
    "sys": None,
    "os": None,
}


def _writes_outside(node: ast.Call) -> bool:
    """open(path, 'w'/'a'/'x'...) with an absolute path or one that climbs with '..'."""
    if not (isinstance(node.func, ast.Name) and node.func.id == "open") or not node.args:
        return False
    mode = (
        node.args[1]
        if len(node.args) > 1
        else next((k.value for k in node.keywords if k.arg == "mode"), None)
    )
    if not (isinstance(mode, ast.Constant) and isinstance(mode.value, str) and set(mode.value) & set("wax+")):
        return False
    path = node.args[0]
    if isinstance(path, ast.Constant) and isinstance(path.value, str):
        return path.value.startswith("/") or ".." in path.value
    return True  # a computed path: cannot tell, show it


def scan_source(source: str, blocked: list[str]) -> list[tuple[int, str]]:
    """(line, what) for each suspicious construct in one cell's code."""
    lines = [ln for ln in source.splitlines() if not ln.lstrip().startswith(("%", "!"))]
    try:
        tree = ast.parse("\n".join(lines))
    except SyntaxError as exc:
        return [(exc.lineno or 1, "does not parse as Python (not scanned)")]
    found: list[tuple[int, str]] = []
    for node in ast.walk(tree):
        line = getattr(node, "lineno", 1)
        if isinstance(node, ast.Attribute):
            if node.attr in blocked:
                found.append((line, f"uses colorlab's {node.attr}, which the exercise asks you to write"))
            elif node.attr in _ATTRS:
                found.append((line, _ATTRS[node.attr]))
        elif isinstance(node, ast.Name):
            if node.id in blocked:
                found.append((line, f"uses colorlab's {node.id}, which the exercise asks you to write"))
            elif node.id in _NAMES:
                found.append((line, _NAMES[node.id]))
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            mods = [a.name for a in node.names] if isinstance(node, ast.Import) else [node.module or ""]
            for m in mods:
                what = _MODULES.get(m.split(".")[0])
                if what:
                    found.append((line, f"imports {what}"))
            if isinstance(node, ast.ImportFrom):
                for a in node.names:
                    if a.name in blocked:
                        found.append(
                            (line, f"imports colorlab's {a.name}, which the exercise asks you to write")
                        )
        elif isinstance(node, ast.Constant) and isinstance(node.value, str) and "/proc" in node.value:
            found.append((line, "/proc"))
        if isinstance(node, ast.Call) and _writes_outside(node):
            found.append((line, "writes a file outside the working folder"))
    return sorted(set(found))


def scan_notebook(path: Path, blocked: list[str]) -> list[str]:
    """NEEDS ATTENTION notes for one submitted notebook: '<file> cell <id> line <n>: <what>'."""
    try:
        nb = nbformat.read(path, as_version=4)
    except Exception:
        return []
    notes = []
    for i, cell in enumerate(nb.cells):
        meta = cell.get("metadata", {}).get("nbgrader", {})
        if cell.cell_type != "code" or meta.get("locked"):
            continue  # locked cells are restored from the release
        where = meta.get("grade_id") or cell.get("id") or f"#{i + 1}"
        for line, what in scan_source(cell.source, blocked):
            notes.append(f"{path.name} cell {where} line {line}: {what}")
    return notes

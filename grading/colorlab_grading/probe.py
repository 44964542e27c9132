"""Plain data between the grader and the student's kernel.

The grader writes a case file (JSON + .npz, no pickles) into the kernel's scratch folder just
before it asks, the kernel runs `KERNEL_CODE` (calls the student's functions on those inputs and
writes what they returned the same way), and the grader decodes the answer with
`np.load(allow_pickle=False)` and `json.loads`, rebuilding only plain values: None, bool, int,
float, numpy scalars, tuples, lists and exact ndarrays. Anything else comes back as an `Opaque`
named after the student's type, which every check rejects. The student's objects never reach
the grader's process, and the expected values never reach the kernel.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

MAX_BYTES = 200 * 1024**2  # an answer file larger than this is refused (RLIMIT_FSIZE is 256 MB)


class Opaque:
    """Stands for a value of a type the grader does not accept (its name is the student's)."""


def _opaque(name: str) -> Opaque:
    safe = "".join(ch for ch in str(name)[:40] if ch.isalnum() or ch == "_") or "object"
    return type(safe, (Opaque,), {})()


def encode_args(args: tuple, arrays: dict[str, np.ndarray]) -> list:
    def enc(x: Any) -> Any:
        if x is None:
            return {"none": 1}
        if isinstance(x, bool):
            return {"b": x}
        if isinstance(x, int):
            return {"i": str(x)}
        if isinstance(x, float):
            return {"f": x.hex()}
        if isinstance(x, str):
            return {"s": x}
        if isinstance(x, (tuple, list)):
            return {"t": [enc(v) for v in x], "list": isinstance(x, list)}
        if isinstance(x, np.ndarray):
            key = f"a{len(arrays)}"
            arrays[key] = x
            return {"a": key}
        raise TypeError(f"cannot send {type(x).__name__} to the kernel")

    return [enc(a) for a in args]


def write_cases(folder: Path, calls: list[tuple[str, tuple]]) -> None:
    """calls: (function name, args) pairs, written as folder/in.json + folder/in.npz."""
    folder.mkdir(parents=True, exist_ok=True)
    arrays: dict[str, np.ndarray] = {}
    plan = [[name, encode_args(args, arrays)] for name, args in calls]
    np.savez(folder / "in.npz", **arrays) if arrays else None
    (folder / "in.json").write_text(json.dumps({"calls": plan}))
    for p in folder.iterdir():
        p.chmod(0o644)


def _decode(x: Any, arrays) -> Any:
    if not isinstance(x, dict) or len(x) > 3:
        return _opaque("malformed")
    if "none" in x:
        return None
    if "b" in x:
        return bool(x["b"]) if isinstance(x["b"], bool) else _opaque("malformed")
    if "i" in x:
        s = x["i"]
        return (
            int(s)
            if isinstance(s, str) and len(s) < 400 and s.lstrip("-").isdigit()
            else _opaque("malformed")
        )
    if "f" in x:
        try:
            return float.fromhex(x["f"])
        except (TypeError, ValueError):
            return _opaque("malformed")
    if "np" in x:
        dtype, hexbytes = x["np"]
        dt = np.dtype(str(dtype)[:8]) if isinstance(dtype, str) else None
        if dt is None or dt.kind not in "biuf" or not isinstance(hexbytes, str):
            return _opaque("malformed")
        raw = bytes.fromhex(hexbytes)
        if len(raw) != dt.itemsize:
            return _opaque("malformed")
        return np.frombuffer(raw, dt)[0]
    if "t" in x:
        items = x["t"]
        if not isinstance(items, list) or len(items) > 100:
            return _opaque("malformed")
        vals = [_decode(v, arrays) for v in items]
        return vals if x.get("list") else tuple(vals)
    if "a" in x:
        key = x["a"]
        if x.get("type") != "ndarray":
            return _opaque(x.get("type", "ndarray subclass"))
        try:
            arr = arrays[key]
        except (KeyError, TypeError):
            return _opaque("malformed")
        return np.array(arr, copy=True) if type(arr) is np.ndarray else _opaque("malformed")
    if "other" in x:
        return _opaque(x["other"])
    return _opaque("malformed")


def read_answers(folder: Path, n: int) -> list[dict]:
    """[{"value": v} or {"error": "Name: message"}, plus "inputs_changed": bool] per call."""
    out_json, out_npz = folder / "out.json", folder / "out.npz"
    if not out_json.is_file() or out_json.is_symlink():
        raise ValueError("the kernel wrote no answers")
    if out_json.stat().st_size > MAX_BYTES or (out_npz.exists() and out_npz.stat().st_size > MAX_BYTES):
        raise ValueError("the answers are too large")
    data = json.loads(out_json.read_text())
    arrays: dict[str, np.ndarray] = {}
    if out_npz.is_file() and not out_npz.is_symlink():
        with np.load(out_npz, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    results = data.get("results") if isinstance(data, dict) else None
    if not isinstance(results, list) or len(results) != n:
        raise ValueError("the kernel's answers do not match the questions")
    out = []
    for r in results:
        if not isinstance(r, dict):
            out.append({"error": "malformed answer", "inputs_changed": False})
        elif "error" in r:
            out.append({"error": str(r["error"])[:300], "inputs_changed": bool(r.get("changed"))})
        else:
            out.append({"value": _decode(r.get("value"), arrays), "inputs_changed": r.get("changed") is True})
    return out


# Runs in the student's kernel (as the text of one cell). Everything it does is on the student's
# side: it can be patched, and then it only spoils the student's own answers.
KERNEL_CODE = r"""
def __colorlab_probe(folder):
    import json, os, traceback
    import numpy as np
    arrays = {}
    if os.path.exists(os.path.join(folder, "in.npz")):
        with np.load(os.path.join(folder, "in.npz"), allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    def dec(x):
        if "none" in x: return None
        if "b" in x: return x["b"]
        if "i" in x: return int(x["i"])
        if "f" in x: return float.fromhex(x["f"])
        if "s" in x: return x["s"]
        if "t" in x:
            v = [dec(i) for i in x["t"]]
            return v if x.get("list") else tuple(v)
        return arrays[x["a"]].copy()
    out_arrays = {}
    def enc(v, depth=0):
        t = type(v)
        if v is None: return {"none": 1}
        if t is bool: return {"b": v}
        if t is int: return {"i": str(v)}
        if t is float: return {"f": v.hex()}
        if isinstance(v, np.generic) and t.__module__ == "numpy" and v.dtype.kind in "biuf":
            return {"np": [v.dtype.str, v.tobytes().hex()]}
        if t in (tuple, list) and depth < 3 and len(v) <= 100:
            return {"t": [enc(i, depth + 1) for i in v], "list": t is list}
        if isinstance(v, np.ndarray):
            key = "r%d" % len(out_arrays)
            out_arrays[key] = np.asarray(v).view(np.ndarray)
            return {"a": key, "type": "ndarray" if t is np.ndarray else t.__name__}
        return {"other": t.__name__}
    calls = json.load(open(os.path.join(folder, "in.json")))["calls"]
    results = []
    for name, args in calls:
        args = [dec(a) for a in args]
        kept = [a.copy() if isinstance(a, np.ndarray) else None for a in args]
        try:
            fn = globals()[name]
        except KeyError:
            results.append({"error": "NameError: %s is not defined" % name})
            continue
        try:
            value = fn(*args)
            r = {"value": enc(value)}
        except Exception as exc:
            r = {"error": "%s: %s" % (type(exc).__name__, str(exc)[:200])}
        r["changed"] = any(k is not None and not (isinstance(a, np.ndarray) and a.shape == k.shape
                                                  and np.array_equal(a, k)) for a, k in zip(args, kept))
        results.append(r)
    if out_arrays:
        np.savez(os.path.join(folder, "out.npz"), **out_arrays)
    with open(os.path.join(folder, "out.json"), "w") as f:
        json.dump({"results": results}, f)
__colorlab_probe(__FOLDER__)
del __colorlab_probe
"""


def kernel_code(folder_in_kernel: str) -> str:
    return KERNEL_CODE.replace("__FOLDER__", repr(folder_in_kernel))

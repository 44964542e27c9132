"""`colorlab bench`: per-frame cost of Follower.step beside the lecture's callback, same frames."""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import replace

import cv2
import numpy as np

from ..config import FollowerConfig
from ..follower import Follower
from .lecture import lecture_callback

__all__ = [
    "bench_frames", "render_fps", "report", "run", "same_choice", "sample_frames", "sim_speed",
    "time_per_frame", "tuner_ms",
]


def bench_frames(n: int = 24, size: tuple[int, int] = (480, 640), seed: int = 0) -> list[np.ndarray]:
    """Frames like the robot's: textured floor, a red ball somewhere, clutter, sensor noise."""
    rng = np.random.default_rng(seed)
    h, w = size
    frames = []
    for _ in range(n):
        img = np.empty((h, w, 3), np.uint8)
        img[:] = rng.integers(60, 140, 3)
        img[h // 2:] = (img[h // 2:] * 0.8).astype(np.uint8)
        for _ in range(rng.integers(0, 6)):
            c = tuple(int(v) for v in rng.integers(0, 256, 3))
            x, y = int(rng.integers(0, w)), int(rng.integers(0, h))
            cv2.rectangle(img, (x, y), (x + int(rng.integers(5, 80)), y + int(rng.integers(5, 80))), c, -1)
        if rng.random() < 0.85:
            r = int(rng.integers(15, 120))
            cv2.circle(img, (int(rng.integers(0, w)), int(rng.integers(h // 4, h))), r, (30, 30, 210), -1)
        noise = rng.normal(0, 6, img.shape)
        frames.append(np.clip(img + noise, 0, 255).astype(np.uint8))
    return frames


def time_per_frame(fn: Callable[[np.ndarray], object], frames: Sequence[np.ndarray],
                   repeats: int = 5) -> float:
    """Median over `repeats` of the mean milliseconds per frame."""
    for f in frames[:3]:
        fn(f)
    runs = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for f in frames:
            fn(f)
        runs.append((time.perf_counter() - t0) * 1000 / len(frames))
    return float(np.median(runs))


def same_choice(frames: Sequence[np.ndarray], a: Follower, b: Follower, tol_px: int = 5) -> float:
    """Fraction of frames on which two followers pick the same target (or both none): centroids
    within tol_px, or within 2% of the frame width for large blobs."""
    agree = 0
    for f in frames:
        sa, sb = a.step(f), b.step(f)
        if sa.blob is None and sb.blob is None:
            agree += 1
        elif sa.blob is not None and sb.blob is not None:
            tol = max(tol_px, 0.02 * f.shape[1])
            agree += abs(sa.blob.cx - sb.blob.cx) <= tol and abs(sa.blob.cy - sb.blob.cy) <= tol
    return agree / len(frames)


def sample_frames() -> list[np.ndarray]:
    """The synthetic sample images at 640x480, or generated frames if sample_images/ is absent."""
    try:
        from ..world.data import load_samples

        frames = [s.image for s in load_samples(source="synthetic")]
    except ValueError:
        frames = []
    return [f for f in frames if f.shape[:2] == (480, 640)] or bench_frames()


def render_fps(size: tuple[int, int], n: int = 10) -> float:
    """Frames per second of colorlab.world.scene for a ball and three clutter objects."""
    from ..world.scene import Camera, Obj, ball_scene, place, render

    scene = ball_scene("red", 1.0, 10.0).with_objects(
        Obj("cube", "blue", *place(1.5, -12), 0.06, role="clutter"),
        Obj("cylinder", "green", *place(0.9, -20), 0.04, role="clutter"),
        Obj("cone", "yellow", *place(1.3, 22), 0.06, role="clutter"))
    cam = Camera(size[1], size[0])
    render(scene, cam)
    t0 = time.perf_counter()
    for i in range(n):
        render(replace(scene, seed=i), cam)
    return n / (time.perf_counter() - t0)


def run(frames: Sequence[np.ndarray] | None = None, repeats: int = 5,
        scene: bool = True) -> dict[str, float]:
    """Time the lecture, the follower at full and half scale, and cvtColor alone; return numbers."""
    frames = list(frames) if frames is not None else sample_frames()
    full = Follower(FollowerConfig())
    half = Follower(FollowerConfig(process_scale=0.5))
    fns = {
        "lecture": lambda f: lecture_callback(f),
        "step": full.step,
        "half": half.step,
        "floor": lambda f: cv2.cvtColor(f, cv2.COLOR_BGR2HSV),
    }
    # Interleaved: each repeat times every function once, so a slow spell of the machine
    # lands on all of them alike and the ratios stay fair.
    runs: dict[str, list[float]] = {k: [] for k in fns}
    for _ in range(repeats):
        for k, fn in fns.items():
            runs[k].append(time_per_frame(fn, frames, 1))
    lecture_ms, step_ms, half_ms, floor_ms = (float(np.median(runs[k])) for k in fns)
    return {
        "frames": len(frames),
        "lecture_ms": lecture_ms,
        "step_ms": step_ms,
        "step_half_ms": half_ms,
        "cvtcolor_ms": floor_ms,
        "step_vs_lecture": step_ms / lecture_ms,
        "half_vs_lecture": half_ms / lecture_ms,
        "half_same_choice": same_choice(frames, full, half),
        **({"render_fps_320": render_fps((240, 320)), "render_fps_640": render_fps((480, 640)),
            "tuner_ms": tuner_ms(frames)} if scene else {}),
    }


def report(r: dict[str, float]) -> str:
    return "\n".join([
        f"frames: {r['frames']} at 640x480 (median of repeated runs, ms per frame)",
        f"  lecture image_callback work      {r['lecture_ms']:7.3f} ms   1.00",
        f"  Follower.step (defaults)         {r['step_ms']:7.3f} ms   "
        f"{r['step_vs_lecture']:.2f} x lecture",
        f"  Follower.step (process_scale .5) {r['step_half_ms']:7.3f} ms   "
        f"{r['half_vs_lecture']:.2f} x lecture",
        f"  cv2.cvtColor alone (the floor)   {r['cvtcolor_ms']:7.3f} ms   "
        f"{r['cvtcolor_ms'] / r['lecture_ms']:.2f} x lecture",
        f"  same target at scale .5: {r['half_same_choice'] * 100:.0f}% of frames",
        *([f"scene renderer: {r['render_fps_320']:.0f} frames/s at 320x240, "
           f"{r['render_fps_640']:.0f} frames/s at 640x480"] if "render_fps_320" in r else []),
        *([f"HSV tuner: {r['tuner_ms']:.1f} ms per slider change at 640x480 (target < 50)"]
          if r.get("tuner_ms") is not None else []),
    ])


def tuner_ms(frames: Sequence[np.ndarray], repeats: int = 3) -> float | None:
    """Milliseconds per HSV-tuner slider change at the frames' size (None without ipywidgets)."""
    try:
        from ..classroom.widgets import HSVTuner
    except ImportError:
        return None
    try:
        tuner = HSVTuner({str(i): f for i, f in enumerate(frames[:5])}, "red")
    except ImportError:
        return None
    runs = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for v in range(150, 170):
            tuner.h_lo.value = v                 # each change recomputes mask, blob and images
        runs.append((time.perf_counter() - t0) * 1000 / 20)
    return float(np.median(runs))


def sim_speed(duration_s: float = 30.0) -> list[tuple[str, float, float]]:
    """(setting, wall seconds, simulated seconds per wall second) for a full-length run."""
    from ..world.scene import Camera
    from ..world.sim import Burger, Scenario, simulate

    out = []
    for label, cam, scale in (("640x480, rendered at 320x240 (default)", Camera(upside_down=True), 0.5),
                              ("640x480, rendered at full size", Camera(upside_down=True), 1.0),
                              ("320x240 camera", Camera(320, 240, upside_down=True), 1.0)):
        t0 = time.perf_counter()
        r = simulate(scenario=Scenario(), duration_s=duration_s, robot=Burger(camera=cam),
                     render_scale=scale, stop_when_settled=False)
        wall = time.perf_counter() - t0
        out.append((label, wall, r.metrics.duration_s / wall))
    return out

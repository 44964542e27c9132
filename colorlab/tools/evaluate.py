"""How good is a detector? Hit rate, centroid error, mask IoU and false positives on samples.

A hit: the centroid of the blob the follower chooses lies inside a true target's bbox. On a
negative (no target of the sample's color) any chosen blob is a false positive.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Callable, Iterable
from dataclasses import dataclass

import cv2
import numpy as np

from ..config import FollowerConfig
from ..follower import Follower
from ..world.data import Sample

__all__ = ["evaluate", "format_table", "Outcome", "Row", "score_sample", "summarize"]


@dataclass(frozen=True)
class Outcome:
    """The follower's answer on one sample, scored."""

    name: str
    color: str
    source: str
    tags: tuple[str, ...]
    negative: bool
    found: bool
    hit: bool
    centroid_error: float | None
    """Pixels from the chosen centroid to the nearest true target centroid (positives)."""
    iou: float | None
    """IoU of the chosen blob's region with the true mask (synthetic positives)."""


def _blob_region(contour: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    region = np.zeros(shape, np.uint8)
    cv2.drawContours(region, [contour], -1, 255, cv2.FILLED)
    return region > 0


def score_sample(sample: Sample, config: FollowerConfig) -> Outcome:
    """Run one Follower step on the sample (image_flip 'none': samples are upright) and score it."""
    color = {} if config.target_color == "custom" else {"target_color": sample.target_color}
    cfg = config.replace(image_flip="none", **color)
    img = sample.image
    step = Follower(cfg).step(img)
    targets = sample.targets
    blob = step.blob
    negative = not targets
    hit, err, iou = False, None, None
    if blob is not None and targets:
        for t in targets:
            x, y, w, h = t["bbox"]
            hit |= x <= blob.cx < x + w and y <= blob.cy < y + h
        err = min(math.dist((blob.cx, blob.cy), t["centroid"]) for t in targets)
        true = sample.mask
        if true is not None:
            chosen = _blob_region(blob.contour, img.shape[:2])
            truth = true > 0
            union = np.logical_or(chosen, truth).sum()
            iou = float(np.logical_and(chosen, truth).sum() / union) if union else 0.0
    return Outcome(sample.name, sample.target_color or "", sample.source, tuple(sample.tags),
                   negative, blob is not None, hit, err, iou)


def evaluate(samples: Iterable[Sample], config: FollowerConfig | None = None,
             progress: Callable[[int], None] | None = None) -> list[Outcome]:
    """Score every sample with `config` (its target_color is set per sample)."""
    cfg = (config or FollowerConfig()).validate()
    out = []
    for i, s in enumerate(samples):
        out.append(score_sample(s, cfg))
        if progress:
            progress(i + 1)
    return out


@dataclass(frozen=True)
class Row:
    group: str
    positives: int
    hit_rate: float | None
    centroid_error: float | None
    iou: float | None
    negatives: int
    false_positive_rate: float | None


def _mean(values: list[float]) -> float | None:
    return float(np.mean(values)) if values else None


def summarize(outcomes: Iterable[Outcome], by: str = "color") -> list[Row]:
    """One row per color (by='color'), per tag (by='tag') or per source (by='source'), plus 'all'."""
    if by not in ("color", "tag", "source"):
        raise ValueError(f"by={by!r}: expected 'color', 'tag' or 'source'")
    groups: dict[str, list[Outcome]] = defaultdict(list)
    outcomes = list(outcomes)
    for o in outcomes:
        keys = o.tags if by == "tag" else (o.color,) if by == "color" else (o.source,)
        for k in keys:
            groups[k].append(o)
    rows = []
    for name, items in [*sorted(groups.items()), ("all", outcomes)]:
        pos = [o for o in items if not o.negative]
        neg = [o for o in items if o.negative]
        rows.append(Row(
            name, len(pos),
            _mean([float(o.hit) for o in pos]),
            _mean([o.centroid_error for o in pos if o.centroid_error is not None and o.hit]),
            _mean([o.iou for o in pos if o.iou is not None]),
            len(neg),
            _mean([float(o.found) for o in neg]),
        ))
    return rows


def format_table(rows: list[Row], title: str = "") -> str:
    def f(v: float | None, pct: bool = False) -> str:
        if v is None:
            return "-"
        return f"{100 * v:.0f}%" if pct else f"{v:.2f}"

    lines = [title] if title else []
    lines.append(f"{'group':<16} {'pos':>4} {'hit':>6} {'err px':>7} {'IoU':>6} {'neg':>4} {'FP':>6}")
    for r in rows:
        lines.append(f"{r.group:<16} {r.positives:>4} {f(r.hit_rate, True):>6} "
                     f"{f(r.centroid_error):>7} {f(r.iou):>6} {r.negatives:>4} "
                     f"{f(r.false_positive_rate, True):>6}")
    return "\n".join(lines)

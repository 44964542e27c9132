"""The open challenge in a notebook (ex6): the public scenarios, and `challenge_preview(decide)`,
which drives the simulated Burger with the student's decide through each of them and shows the
animation and the scores (the same metrics and score as the class challenge)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from ..world.challenge import PUBLIC, Challenge, Episode, run_episode
from .lang import current, tr

__all__ = ["challenge_preview", "preview_table", "show_scenarios"]

# The words this module shows: English here, the other languages in the catalogue (lang.tr)
HEAD = ("scenario", "reached", "time to stop (s)", "path (m)", "oscillation (/s)", "collided",
        "bad commands", "score")
TOTAL = "mean score {s:.1f} / 100, reached {r} of {n}"
GOAL = {"reach": "stop 0.15-0.6 m in front of the ball, facing it", "stay": "no ball to follow: stay put"}


def _lang(lang: str | None) -> str:
    return lang or current()


def _name(c: Challenge, lang: str) -> str:
    return tr(c.name, lang)


def preview_table(episodes: Sequence[Episode], lang: str | None = None) -> str:
    """The scores as a Markdown table, then the mean score and how many were reached."""
    lg = _lang(lang)
    yes, no = tr("yes", lg), tr("no", lg)
    head = [tr(h, lg) for h in HEAD]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for e in episodes:
        m = e.metrics
        t = "-" if m["time_to_stop_s"] is None else f"{m['time_to_stop_s']:.1f}"
        lines.append(f"| {_name(e.challenge, lg)} | {yes if m['reached'] else no} | {t} | "
                     f"{m['path_m']:.2f} | {m['oscillation_per_s']:.2f} | "
                     f"{yes if m['collided'] else no} | {m['bad_commands']} | {e.score:g} |")
    n = len(episodes)
    mean = sum(e.score for e in episodes) / n if n else 0.0
    reached = sum(bool(e.metrics["reached"]) for e in episodes)
    return "\n".join(lines) + "\n\n" + tr(TOTAL, lg, s=mean, r=reached, n=n)


def show_scenarios(scenarios: Sequence[Challenge] = PUBLIC, lang: str | None = None) -> None:
    """Show what the camera sees at the start of each scenario, with its name and goal."""
    from ..world.sim import Burger, _scene_at, camera_frame
    from .plots import show_images

    lg = _lang(lang)
    bot = Burger()
    frames, titles = [], []
    for c in scenarios:
        s = c.scenario
        tx = np.cos(np.radians(s.bearing_deg)) * s.distance_m + bot.camera_forward_m
        ty = np.sin(np.radians(s.bearing_deg)) * s.distance_m
        target = None if s.vanish_at_s is not None and s.vanish_at_s <= 0 else (tx, ty)
        scene = _scene_at(s, 0.0, (bot.camera_forward_m, 0.0, 0.0), target, (tx, ty), c.seed * 100003)
        upright = camera_frame(scene, bot.camera, 0.5)[::-1, ::-1]     # the camera hangs upside down
        frames.append(np.ascontiguousarray(upright))
        titles.append(f"{_name(c, lg)}\n({tr(GOAL[c.goal], lg)})")
    show_images(*frames, titles=titles, width=3.6, cols=3)


_PLAIN = (dict, list, set, tuple, int, float, str, bool, type(None))
_SHELL = {"In", "Out", "exit", "quit", "get_ipython", "episodes"}


def _module_state(decide: Callable) -> Callable[[], None]:
    """A function that sets decide's module-level variables (plain values: numbers, strings,
    lists, dicts...) back to what they are now."""
    import copy

    g = getattr(decide, "__globals__", None)
    if g is None:
        return lambda: None
    saved = {}
    for k, v in g.items():
        if k.startswith("_") or k in _SHELL or not isinstance(v, _PLAIN):
            continue
        try:
            saved[k] = copy.deepcopy(v)
        except Exception:  # noqa: BLE001 - what cannot be copied is left as it is
            pass

    def restore() -> None:
        for k, v in saved.items():
            g[k] = copy.deepcopy(v)

    return restore


def challenge_preview(decide: Callable[[np.ndarray, str], Any], scenarios: Sequence[Challenge] = PUBLIC,
                      animate: bool | str = "best and worst", lang: str | None = None,
                      display: bool = True, **sim_kw: Any) -> list[Episode]:
    """Drive the simulated Burger with `decide` through each scenario; show the scores and the
    animations (`animate`: "best and worst" runs, True for every run, a scenario's name, or False)
    and return the episodes. The class challenge scores the same way on scenarios you have not seen.

    An animation keeps every 15th frame (2 a second): a few MB each in the saved notebook.
    """
    restore = _module_state(decide)
    episodes = []
    for c in scenarios:
        restore()                 # as the class challenge's fresh import of team.py does
        episodes.append(run_episode(decide, c, keep_frames=15 if animate else 0, **sim_kw))
    if display:
        from IPython.display import HTML, Markdown
        from IPython.display import display as show

        from .plots import animation_html

        lg = _lang(lang)
        show(Markdown(preview_table(episodes, lg)))
        for e in _to_animate(episodes, animate):
            show(Markdown(f"**{_name(e.challenge, lg)}** ({e.score:g})"))
            show(HTML(animation_html(e.result, fps=4)))
    return episodes


def _to_animate(episodes: Sequence[Episode], animate: bool | str) -> list[Episode]:
    if animate is True:
        return list(episodes)
    if not animate or not episodes:
        return []
    if animate == "best and worst":
        best = max(episodes, key=lambda e: e.score)
        worst = min(episodes, key=lambda e: e.score)
        return [best] if best is worst else [best, worst]
    return [e for e in episodes if animate in (e.challenge.name, tr(e.challenge.name, "ko"))]

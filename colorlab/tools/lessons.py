"""Which lesson notebooks a language has: the one place the hub and the student bundle ask.

English lessons are notebooks/NN_*.ipynb. Another language's are notebooks/<lang>/NN_*.ipynb
(where generated lessons go); a lesson not yet in that language falls back to its English one.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["LANGS", "NOTEBOOKS", "languages_present", "lesson_notebooks"]

NOTEBOOKS = Path(__file__).resolve().parents[2] / "notebooks"
LANGS = ("en", "ko")


def lesson_notebooks(lang: str = "en", notebooks: Path = NOTEBOOKS) -> list[Path]:
    """The lessons for `lang` in teaching order, English where `lang` has no version of one."""
    if lang not in LANGS:
        raise ValueError(f"unknown lesson language {lang!r}; known: {', '.join(LANGS)}")
    english = sorted(Path(notebooks).glob("[0-9][0-9]_*.ipynb"))
    if lang == "en":
        return english
    own = {p.name: p for p in sorted((Path(notebooks) / lang).glob("[0-9][0-9]_*.ipynb"))}
    names = {p.name for p in english}
    return sorted(
        [own.get(p.name, p) for p in english] + [p for n, p in own.items() if n not in names],
        key=lambda p: p.name,
    )


def languages_present(notebooks: Path = NOTEBOOKS) -> list[str]:
    """English, plus every language that has at least one lesson of its own."""
    return ["en"] + [lang for lang in LANGS[1:] if any((Path(notebooks) / lang).glob("[0-9][0-9]_*.ipynb"))]

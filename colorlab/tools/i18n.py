"""One source for every language: the English notebook plus a catalog of translated markdown.

A catalog (i18n/<lang>/lessons/<notebook>.md, i18n/<lang>/exercises/<assignment>/<notebook>.md)
holds one block per English markdown cell, opened by a marker `<!-- en HASH -->` where HASH
starts the sha256 of the English text it translates. A translated notebook is the English one
with only its markdown replaced: code cells are copied, never translated, so they cannot drift;
an English cell edited without its translation has a new hash and no block, and `check` fails.

    python -m colorlab.tools.i18n build      # regenerate notebooks/<lang>/ from the catalogs
    python -m colorlab.tools.i18n check      # what is missing or stale (exit 1 if anything)
    python -m colorlab.tools.i18n todo       # the English text of every cell still to translate
"""

from __future__ import annotations

import argparse
import copy
import hashlib
import json
import re
import sys
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

__all__ = ["Problem", "all_problems", "build", "exercise_catalog", "exercise_pairs", "lesson_pairs",
           "load_catalog", "main", "parse_catalog", "problems", "read_nb", "source_of", "text_hash",
           "translate", "write_nb"]

ROOT = Path(__file__).resolve().parents[2]
NOTEBOOKS = ROOT / "notebooks"
EXERCISES = ROOT / "exercises"
I18N = ROOT / "i18n"
LANGUAGES = ("ko",)
HASH_CHARS = 12
_MARKER = re.compile(r"^<!-- en ([0-9a-f]{" + str(HASH_CHARS) + r"}) -->[ \t]*$", re.M)


def text_hash(text: str) -> str:
    """The first 12 hex digits of the sha256 of a cell's English source."""
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:HASH_CHARS]


def source_of(cell: dict) -> str:
    src = cell.get("source", "")
    return "".join(src) if isinstance(src, list) else src


def read_nb(path: Path) -> dict:
    return json.loads(path.read_text(encoding="utf-8"))


def write_nb(nb: dict, path: Path) -> None:
    """Write as nbformat does (sorted keys, indent 1, UTF-8 kept), so files are stable."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(nb, sort_keys=True, indent=1, ensure_ascii=False) + "\n", encoding="utf-8")


def parse_catalog(text: str) -> dict[str, str]:
    """{english hash: translated markdown}; text before the first marker is a comment."""
    marks = list(_MARKER.finditer(text))
    out: dict[str, str] = {}
    for i, m in enumerate(marks):
        end = marks[i + 1].start() if i + 1 < len(marks) else len(text)
        h = m.group(1)
        if h in out:
            raise ValueError(f"the catalog has two blocks for English hash {h}")
        out[h] = text[m.end():end].strip("\n")
    return out


def load_catalog(path: Path) -> dict[str, str]:
    return parse_catalog(path.read_text(encoding="utf-8")) if path.exists() else {}


@dataclass(frozen=True)
class Problem:
    notebook: str
    cell: int
    kind: str        # "missing" (English without translation) or "stale" (translation of no English)
    hash: str
    english: str

    def line(self) -> str:
        first = self.english.strip().splitlines()[0] if self.english.strip() else ""
        return f"{self.notebook} cell {self.cell}: {self.kind} translation (en {self.hash}) {first[:60]!r}"


def problems(nb: dict, catalog: dict[str, str], name: str) -> list[Problem]:
    found, out = set(), []
    for i, cell in enumerate(nb["cells"]):
        if cell["cell_type"] != "markdown":
            continue
        h = text_hash(source_of(cell))
        found.add(h)
        if h not in catalog:
            out.append(Problem(name, i, "missing", h, source_of(cell)))
        elif not catalog[h].strip():
            out.append(Problem(name, i, "missing", h, source_of(cell)))
    out += [Problem(name, -1, "stale", h, t) for h, t in catalog.items() if h not in found]
    return out


def translate(nb: dict, catalog: dict[str, str], lang: str, name: str = "notebook") -> dict:
    """A copy of nb with every markdown cell in `lang`; code cells and metadata untouched."""
    bad = [p for p in problems(nb, catalog, name) if p.kind == "missing"]
    if bad:
        raise ValueError("no translation for: " + "; ".join(p.line() for p in bad)
                         + " (run: python -m colorlab.tools.i18n todo)")
    out = copy.deepcopy(nb)
    for cell in out["cells"]:
        if cell["cell_type"] == "markdown":
            text = catalog[text_hash(source_of(cell))]
            cell["source"] = text.splitlines(keepends=True)
    out.setdefault("metadata", {})["colorlab"] = {"lang": lang}
    return out


def lesson_pairs(lang: str) -> list[tuple[Path, Path, Path]]:
    """(English lesson, its catalog, the generated translation) for every lesson."""
    return [(p, I18N / lang / "lessons" / f"{p.stem}.md", NOTEBOOKS / lang / p.name)
            for p in sorted(NOTEBOOKS.glob("*.ipynb"))]


def exercise_pairs(lang: str) -> list[tuple[Path, Path]]:
    """(exercise master, its catalog) for every exercise notebook."""
    return [(p, I18N / lang / "exercises" / p.parent.name / f"{p.stem}.md")
            for p in sorted(EXERCISES.glob("*/*.ipynb"))]


def exercise_catalog(lang: str, assignment: str, notebook: str) -> dict[str, str]:
    return load_catalog(I18N / lang / "exercises" / assignment / f"{notebook}.md")


def build(lang: str) -> list[Path]:
    """Regenerate notebooks/<lang>/ from the English lessons and their catalogs."""
    written = []
    for en, cat, out in lesson_pairs(lang):
        nb = translate(read_nb(en), load_catalog(cat), lang, en.name)
        write_nb(nb, out)
        written.append(out)
    return written


def all_problems(lang: str) -> list[Problem]:
    out: list[Problem] = []
    for en, cat, _ in lesson_pairs(lang):
        out += problems(read_nb(en), load_catalog(cat), en.name)
    for en, cat in exercise_pairs(lang):
        out += problems(read_nb(en), load_catalog(cat), f"{en.parent.name}/{en.name}")
    return out


def _print(lines: Iterable[str]) -> None:
    for line in lines:
        print(line)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m colorlab.tools.i18n", description=__doc__.splitlines()[0])
    ap.add_argument("action", choices=["build", "check", "todo"])
    ap.add_argument("--lang", default="ko", choices=LANGUAGES)
    args = ap.parse_args(argv)
    if args.action == "build":
        _print(f"wrote {p.relative_to(ROOT)}" for p in build(args.lang))
        return 0
    found = all_problems(args.lang)
    if args.action == "check":
        _print(p.line() for p in found)
        print(f"{len(found)} problem(s)")
        return 1 if found else 0
    for p in found:
        if p.kind == "missing":
            print(f"=== {p.notebook} cell {p.cell}\n<!-- en {p.hash} -->\n{p.english}\n")
        else:
            print(f"=== {p.notebook}: stale block en {p.hash} (its English is gone):\n{p.english}\n")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

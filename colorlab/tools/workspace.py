"""The folder `./kit lab` opens for a student: the lessons and the released exercises, in one language.

    lab/lessons/00_setup_and_images.ipynb ...        (notebooks/ or notebooks/ko/)
    lab/exercises/ex1_hsv_masks/hsv_masks.ipynb ...  (nbgrader's student version, markdown translated)

A file is copied when it is missing, or when the student has not changed the copy made last time
(so an updated lesson arrives, and a student's own work is never overwritten). The masters in
exercises/ (solutions, hidden tests) are never copied: only what `colorlab grade release` makes.
Also writes the JupyterLab configuration a student gets: nbgrader's instructor tools off, and the
interface in the chosen language.

    python -m colorlab.tools.workspace --lang ko [--dest lab]   # prints the folder to open
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

from . import i18n

__all__ = ["jupyter_config", "main", "pick_lang", "prepare", "released", "student_copy"]

ROOT = i18n.ROOT
RELEASE = ROOT / "grading" / "release"
LOCALES = {"en": "en", "ko": "ko_KR"}
# nbgrader's instructor parts: the "Create Assignment" sidebar, formgrader, the course list
NBGRADER_LAB = ("@jupyter/nbgrader",)
NBGRADER_SERVER = ("nbgrader.server_extensions.formgrader", "nbgrader.server_extensions.course_list",
                   "nbgrader.server_extensions.assignment_list")


def _digest(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def pick_lang(explicit: str | None = None, env: dict[str, str] | None = None) -> str:
    """--lang, else COLORLAB_LANG, else the locale (LANG/LC_ALL starting with 'ko'), else English."""
    env = os.environ if env is None else env
    for value in (explicit, env.get("COLORLAB_LANG"), env.get("LC_ALL"), env.get("LANG")):
        if value:
            code = value.strip().lower()[:2]
            if code in LOCALES:
                return code
            if value is explicit or value == env.get("COLORLAB_LANG"):
                raise ValueError(f"language {value!r}: choose one of {', '.join(LOCALES)}")
    return "en"


def released(assignments: list[str], release: Path = RELEASE) -> dict[str, list[Path]]:
    """The student versions of the assignments, releasing (nbgrader) those missing or out of date."""
    stale = []
    for a in assignments:
        masters = sorted((ROOT / "exercises" / a).glob("*.ipynb"))
        outs = [release / a / m.name for m in masters]
        fresh = [o.exists() and o.stat().st_mtime >= m.stat().st_mtime
                 for m, o in zip(masters, outs, strict=True)]
        if not all(fresh):
            stale.append(a)
    if stale:
        cmd = [sys.executable, "-m", "colorlab.tools.cli", "grade", "release", ",".join(stale)]
        run = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
        if run.returncode != 0:
            raise RuntimeError(f"colorlab grade release {','.join(stale)} failed:\n{run.stdout}{run.stderr}")
    return {a: sorted((release / a).glob("*.ipynb")) for a in assignments}


def student_copy(nb_path: Path, lang: str, assignment: str) -> dict:
    """A released exercise in `lang`. nbgrader's locked cells must reach the grader unchanged (else
    it restores them and the batch flags "locked cell edited"), so their translation goes in a new
    cell just above each, and the original is kept, collapsed (source_hidden is not checksummed)."""
    nb = i18n.read_nb(nb_path)
    nb.setdefault("metadata", {})["colorlab"] = {"lang": lang}
    if lang == "en":
        return nb
    catalog = i18n.exercise_catalog(lang, assignment, nb_path.stem)
    missing = [p for p in i18n.problems(nb, catalog, nb_path.name) if p.kind == "missing"]
    if missing:
        raise ValueError("no translation for: " + "; ".join(p.line() for p in missing))
    cells = []
    for c in nb["cells"]:
        if c["cell_type"] == "markdown":
            text = catalog[i18n.text_hash(i18n.source_of(c))]
            grader = c.get("metadata", {}).get("nbgrader")
            if grader:
                cells.append({"cell_type": "markdown", "id": f"{c.get('id', 'cell')}-{lang}"[:64],
                              "metadata": {"colorlab": {"translation_of": grader.get("grade_id")}},
                              "source": text.splitlines(keepends=True)})
                c.setdefault("metadata", {}).setdefault("jupyter", {})["source_hidden"] = True
            else:
                c["source"] = text.splitlines(keepends=True)
        cells.append(c)
    nb["cells"] = cells
    return nb


def _student_bytes(nb_path: Path, lang: str, assignment: str) -> bytes:
    nb = student_copy(nb_path, lang, assignment)
    return (json.dumps(nb, sort_keys=True, indent=1, ensure_ascii=False) + "\n").encode("utf-8")


class _Copier:
    """Copies files into dest unless the student changed the last copy (hashes kept in a record)."""

    def __init__(self, dest: Path) -> None:
        self.dest = dest
        self.record_path = dest / ".colorlab-copies.json"
        try:
            self.record: dict[str, str] = json.loads(self.record_path.read_text())
        except (OSError, ValueError):
            self.record = {}
        self.kept: list[str] = []

    def put(self, rel: str, data: bytes) -> None:
        target = self.dest / rel
        if target.exists():
            current = _digest(target.read_bytes())
            if current == _digest(data):
                self.record[rel] = current
                return
            if self.record.get(rel) != current:         # the student's own work: keep it
                self.kept.append(rel)
                return
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_bytes(data)
        self.record[rel] = _digest(data)

    def save(self) -> None:
        self.record_path.write_text(json.dumps(self.record, indent=1, sort_keys=True))


def jupyter_config(config_dir: Path, lang: str) -> dict[str, str]:
    """Write the student's JupyterLab configuration; the environment variables that select it."""
    conf = config_dir / "config"
    (conf / "labconfig").mkdir(parents=True, exist_ok=True)
    (conf / "labconfig" / "page_config.json").write_text(
        json.dumps({"disabledExtensions": {name: True for name in NBGRADER_LAB}}, indent=1))
    (conf / "jupyter_server_config.json").write_text(json.dumps(
        {"ServerApp": {"jpserver_extensions": {name: False for name in NBGRADER_SERVER}}}, indent=1))
    settings = config_dir / f"settings-{lang}"
    plugin = settings / "@jupyterlab" / "translation-extension" / "plugin.jupyterlab-settings"
    plugin.parent.mkdir(parents=True, exist_ok=True)
    plugin.write_text(json.dumps({"locale": LOCALES[lang]}, indent=1))
    return {"JUPYTER_CONFIG_PATH": str(conf), "JUPYTERLAB_SETTINGS_DIR": str(settings)}


def prepare(dest: Path, lang: str, release: Path = RELEASE) -> tuple[Path, list[str]]:
    """Fill dest with the lessons and exercises in `lang`; (dest, files kept because edited)."""
    dest.mkdir(parents=True, exist_ok=True)
    copier = _Copier(dest)
    lessons = sorted((i18n.NOTEBOOKS if lang == "en" else i18n.NOTEBOOKS / lang).glob("*.ipynb"))
    if not lessons:
        raise FileNotFoundError(f"no lessons for language {lang!r} (python -m colorlab.tools.i18n build)")
    for p in lessons:
        copier.put(f"lessons/{p.name}", p.read_bytes())
    assignments = sorted(p.name for p in (ROOT / "exercises").iterdir() if p.is_dir())
    for a, notebooks in released(assignments, release).items():
        for nb in notebooks:
            copier.put(f"exercises/{a}/{nb.name}", _student_bytes(nb, lang, a))
        for extra in (release / a).iterdir():                  # data files released with it
            if extra.is_file() and extra.suffix != ".ipynb":
                copier.put(f"exercises/{a}/{extra.name}", extra.read_bytes())
    copier.save()
    shutil.rmtree(dest / "lessons" / ".ipynb_checkpoints", ignore_errors=True)
    return dest, copier.kept


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m colorlab.tools.workspace",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--lang", help="en or ko (default: COLORLAB_LANG, else the locale)")
    ap.add_argument("--dest", default=os.environ.get("COLORLAB_LAB_DIR") or str(ROOT / "lab"),
                    help="the folder to fill (default: COLORLAB_LAB_DIR, else lab/)")
    ap.add_argument("--env-file", help="write the JupyterLab environment variables here (sh syntax)")
    args = ap.parse_args(argv)
    try:
        lang = pick_lang(args.lang)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    dest, kept = prepare(Path(args.dest), lang)
    for rel in kept:
        print(f"kept your edited {rel} (delete it to get the current version)", file=sys.stderr)
    if args.env_file:
        env = jupyter_config(Path(args.dest).resolve().parent / ".kit-lab", lang)
        Path(args.env_file).write_text("".join(f"export {k}='{v}'\n" for k, v in env.items()))
    print(dest)
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

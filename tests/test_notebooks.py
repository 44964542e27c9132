"""Every lesson runs top to bottom headless, and the notebooks are committed without outputs."""

import json
import shutil
import time
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
TIMINGS: dict[str, float] = {}


def test_the_lessons_are_all_there():
    names = [p.stem[:2] for p in NOTEBOOKS]
    assert names == [f"{i:02d}" for i in range(9)]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_committed_without_outputs(path):
    nb = json.loads(path.read_text())
    for cell in nb["cells"]:
        if cell["cell_type"] == "code":
            assert cell["outputs"] == [] and cell["execution_count"] is None, path.name


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_runs_headless(path, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)                      # files a lesson writes land here
    monkeypatch.delenv("MPLBACKEND", raising=False)  # the kernel's inline backend, as in JupyterLab
    nb = nbformat.read(path, as_version=4)
    start = time.monotonic()
    client = NotebookClient(nb, timeout=240, kernel_name="python3",
                            resources={"metadata": {"path": str(tmp_path)}})
    client.execute()
    TIMINGS[path.stem] = time.monotonic() - start
    errors = [o for c in nb.cells for o in c.get("outputs", [])
              if o.get("output_type") == "error" or o.get("name") == "stderr"]
    assert not errors, errors[:1]
    assert any(c.get("outputs") for c in nb.cells if c.cell_type == "code")
    if "plt." in path.read_text() or "show_images(" in path.read_text():
        pictures = [o for c in nb.cells for o in c.get("outputs", []) if "image/png" in o.get("data", {})]
        assert pictures, "a lesson with plots showed none"


def test_whole_set_runs_in_under_five_minutes():
    if len(TIMINGS) < len(NOTEBOOKS):
        pytest.skip("runs after the notebooks (not all ran in this session)")
    total = sum(TIMINGS.values())
    print(f"notebooks: {total:.1f} s in all; " + ", ".join(f"{k} {v:.1f}s" for k, v in TIMINGS.items()))
    assert total < 300


def test_widgets_respond_headless():
    from colorlab.classroom import widgets
    from colorlab.world.data import load_samples

    tuner = widgets.HSVTuner({s.name: s.image for s in load_samples(tags="basic")}, "red")
    before = tuner.mask_view.value
    assert tuner.last_blob is not None and "wraps through 0" in tuner.note.value
    tuner.h_hi.value = 40                   # hue 170 -> 40: orange and yellow join
    assert tuner.mask_view.value != before
    tuner._copy()
    assert tuner.copy_text.value == "HSVRange((170, 100, 80), (40, 255, 255))"
    shutil.rmtree(ROOT / "notebooks" / ".ipynb_checkpoints", ignore_errors=True)

"""examples/online_adaptation.ipynb, executed headless as a reader would run it."""

import json
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

NOTEBOOK = Path(__file__).resolve().parents[2] / "examples" / "online_adaptation.ipynb"


def execute(folder: Path, overrides: str):
    """The notebook executed in ``folder``, with ``overrides`` after its parameters cell."""
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    # As papermill does: a cell after the one tagged "parameters" overrides it.
    tagged = [i for i, c in enumerate(notebook.cells) if "parameters" in c.metadata.get("tags", [])]
    assert len(tagged) == 1
    notebook.cells.insert(tagged[0] + 1, nbformat.v4.new_code_cell(overrides))
    nbclient.NotebookClient(notebook, timeout=120, kernel_name="python3",
                            resources={"metadata": {"path": str(folder)}}).execute()
    return notebook


def stdout_of(cell) -> str:
    return "".join(o.text for o in cell.outputs
                   if o.output_type == "stream" and o.name == "stdout")


@pytest.mark.skipif(not NOTEBOOK.exists(), reason="examples/ is not installed with the package")
def test_notebook_is_stored_without_outputs():
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    code = [cell for cell in notebook.cells if cell.cell_type == "code"]
    assert code and all(not c.outputs and c.execution_count is None for c in code)


@pytest.mark.skipif(not NOTEBOOK.exists(), reason="examples/ is not installed with the package")
def test_notebook_runs_a_short_e1_and_shows_its_figures_and_summary(tmp_path, monkeypatch):
    # Meshcat is a localhost server: allow it (the kernel inherits the environment).
    monkeypatch.setenv("DRAKE_ALLOW_NETWORK", "meshcat")
    notebook = execute(tmp_path, "duration = 10.4\nuse_meshcat = True")
    outputs = [o for cell in notebook.cells for o in cell.get("outputs", [])]
    assert any(stdout_of(cell).startswith("Meshcat: http://localhost:")
               for cell in notebook.cells if cell.cell_type == "code")
    assert not [o for o in outputs if o.output_type == "error"]
    images = [o for o in outputs if "image/png" in o.get("data", {})]
    assert len(images) == 3  # paths, dissonance, weight change
    summary = json.loads(stdout_of(notebook.cells[-2]))
    assert summary["segments"] == 13  # 10.4 s / 0.8 s
    # E1's obstacle is met about 7 s in, and the learner reacts to it.
    assert 1 <= summary["collisions"] <= summary["learning_segments"]
    assert summary["weight_change_near_obstacles"]["share"] > 0.5

"""docs/tutorial.ipynb runs from top to bottom (on short settings), so it cannot rot."""

from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat", reason="the test extra: pip install 'devcomp[test]'")
nbclient = pytest.importorskip("nbclient", reason="the test extra: pip install 'devcomp[test]'")

NOTEBOOK = Path(__file__).resolve().parents[2] / "docs" / "tutorial.ipynb"
SHORT = {"steps": 50, "population": 4, "generations": 6, "envs": 2, "seed": 1, "every": 10}


def test_the_tutorial_runs_on_short_settings(tmp_path):
    nb = nbformat.read(NOTEBOOK, as_version=4)
    tagged = [i for i, cell in enumerate(nb.cells) if "parameters" in cell.metadata.get("tags", [])]
    assert len(tagged) == 1, "the notebook needs exactly one cell tagged `parameters`"
    defaults = {}
    exec(nb.cells[tagged[0]].source, {}, defaults)
    assert set(SHORT) | {"out"} == set(defaults), "the parameter cell and this test disagree"
    # as papermill does: a cell right after the parameters overrides them
    overrides = "".join(f"{k} = {v!r}\n" for k, v in {**SHORT, "out": str(tmp_path / "runs")}.items())
    injected = nbformat.v4.new_code_cell(overrides, metadata={"tags": ["injected-parameters"]})
    nb.cells.insert(tagged[0] + 1, injected)
    nbclient.NotebookClient(
        nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    ).execute()
    outputs = [o for cell in nb.cells if cell.cell_type == "code" for o in cell.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    kinds = [kind for o in outputs for kind in o.get("data", {})]
    assert kinds.count("image/png") >= 3, f"timeseries, trajectories, the table's plot: {kinds}"
    assert "image/gif" in kinds, f"the champion's walk: {kinds}"
    run = tmp_path / "runs" / "dc-E2-seed1"
    assert (run / "champion.npz").is_file() and (run / "walk.gif").is_file()
    assert (run / "replay" / "walk-front.html").is_file()

"""The tutorial notebook (examples/tutorial.ipynb) runs top to bottom in a
fresh kernel: it builds the closed loop, draws it, flies a loss with
Meshcat, plans with RRT_FLY and runs a small campaign (issue 25).  Run in a
scratch directory, so that nothing is written into the checkout."""

import pathlib
import shutil

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]


def test_the_tutorial_notebook_runs_top_to_bottom(tmp_path):
    nbformat = pytest.importorskip("nbformat", reason="the test extra installs nbformat")
    nbclient = pytest.importorskip("nbclient", reason="the test extra installs nbclient")
    src = ROOT / "examples" / "tutorial.ipynb"
    nb = nbformat.read(src, as_version=4)
    assert all(not c.get("outputs") for c in nb.cells if c.cell_type == "code"), \
        "commit the notebook without outputs"
    (tmp_path / "campaigns").mkdir()
    shutil.copy(ROOT / "examples" / "campaigns" / "tiny.yaml", tmp_path / "campaigns")
    client = nbclient.NotebookClient(nb, timeout=600, kernel_name="python3",
                                     resources={"metadata": {"path": str(tmp_path)}})
    client.execute()
    text = "\n".join(o.get("text", "") for c in nb.cells if c.cell_type == "code"
                     for o in c.get("outputs", []) if o.get("output_type") == "stream")
    assert "reached goal" in text, text[-2000:]
    assert "exit status 0" in text, text[-2000:]
    assert (tmp_path / "tutorial_replay.html").stat().st_size > 10_000
    assert (tmp_path / "tutorial_plan.png").exists()
    assert not any(o.get("output_type") == "error" for c in nb.cells
                   for o in c.get("outputs", []))

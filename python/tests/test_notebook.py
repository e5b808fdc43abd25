"""The example notebook runs end to end (nbclient) and shows what it says."""

import pathlib

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")
pytest.importorskip("matplotlib")
pytest.importorskip("distributed")

NOTEBOOK = pathlib.Path(__file__).resolve().parents[2] / "docs" / "examples" / "platoon-quickstart.ipynb"


def outputs(cell):
    text, images = "", 0
    for o in cell.get("outputs", []):
        text += o.get("text", "")
        data = o.get("data", {})
        text += data.get("text/plain", "")
        images += "image/png" in data
    return text, images


def test_the_quickstart_notebook_runs_and_shows_its_results(tmp_path):
    nb = nbformat.read(NOTEBOOK, as_version=4)
    nbclient.NotebookClient(nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}).execute()
    code = [c for c in nb.cells if c.cell_type == "code"]
    texts = [outputs(c)[0] for c in code]
    images = sum(outputs(c)[1] for c in code)
    everything = "\n".join(texts)
    assert "car1 hit leader (gap -0.1698 m)" in everything
    assert "PROVED margin 2.205950902837864 m" in everything
    assert "REFUTED car1 hit leader at t = 18.2 s" in everything
    assert "certified [5.882358551025391, 5.88260855102539] via affine" in everything
    assert images >= 2  # the run's plot and the sweep's
    assert "11.859846" in texts[-1]  # the map's wn = 0.4 row

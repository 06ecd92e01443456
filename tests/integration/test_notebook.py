"""The quick-start notebook (examples/quickstart.ipynb) runs from top to bottom, with nbclient and ipykernel."""

from __future__ import annotations

from pathlib import Path

import pytest

NOTEBOOK = Path(__file__).resolve().parents[2] / "examples" / "quickstart.ipynb"


def test_quickstart_notebook_runs(tmp_path: Path) -> None:
    nbformat = pytest.importorskip("nbformat", reason="needs the notebook extra: pip install iicontrol[notebook]")
    nbclient = pytest.importorskip("nbclient", reason="needs the notebook extra: pip install iicontrol[notebook]")
    pytest.importorskip("ipykernel", reason="needs the notebook extra: pip install iicontrol[notebook]")
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    client = nbclient.NotebookClient(
        notebook, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    )
    client.execute()  # raises CellExecutionError naming the cell on the first error
    printed = "".join(
        out.get("text", "") for cell in notebook.cells if cell.cell_type == "code" for out in cell.get("outputs", [])
    )
    assert "status ok" in printed and "hover spectrum" in printed
    images = [out for cell in notebook.cells for out in cell.get("outputs", []) if "image/png" in out.get("data", {})]
    assert len(images) >= 2  # Result.plot and plot_results figures are shown inline
    assert (tmp_path / "flight.gif").is_file()

"""The notebooks: committed with their outputs (so a reader browsing the repository sees the
figures), importing only the public API, and reproduced by a fresh run."""

import nbformat
import pytest

from .conftest import ROOT

NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))


def test_the_five_notebooks_are_there():
    names = {p.name for p in NOTEBOOKS}
    assert {"01-quickstart.ipynb", "02-pareto.ipynb", "03-paper.ipynb", "04-kinematic-modes.ipynb",
            "05-three-models.ipynb"} <= names  # fmt: skip


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_is_committed_with_outputs_and_uses_the_public_api(path):
    nb = nbformat.read(path, as_version=4)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert all(c.execution_count is not None for c in code), "run `foilopt regenerate` to store the outputs"
    assert not [o for c in code for o in c.outputs if o.output_type == "error"]
    assert any(o.get("data", {}).get("image/png") for c in code for o in c.outputs), "no figure in the notebook"
    for cell in code:
        for line in cell.source.splitlines():
            if line.startswith(("import ", "from ")) and "foilopt" in line:
                assert line.strip() == "import foilopt", line


def _texts(nb):
    """Every text output of a notebook, cell by cell. Consecutive stdout chunks of a cell are one
    text: how the kernel splits a cell's prints into messages depends on timing, not on content."""
    out = []
    for cell in nb.cells:
        if cell.cell_type != "code":
            continue
        streaming = False
        for o in cell.outputs:
            if o.output_type == "stream" and o.name == "stdout":
                if streaming:
                    out[-1] += o.text
                else:
                    out.append(o.text)
                streaming = True
                continue
            if o.output_type == "stream":  # stderr (warnings) is not compared, and does not split stdout
                continue
            streaming = False
            if o.output_type in ("execute_result", "display_data") and "text/plain" in o.get("data", {}):
                if "image/png" not in o["data"]:  # a figure's repr names its id: not a result
                    out.append(o["data"]["text/plain"])
    return out


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_a_fresh_run_gives_the_committed_outputs(path):
    nbclient = pytest.importorskip("nbclient", reason="the test extras install nbclient and ipykernel")
    committed = nbformat.read(path, as_version=4)
    fresh = nbformat.read(path, as_version=4)
    nbclient.NotebookClient(fresh, timeout=900, kernel_name="python3",
                            resources={"metadata": {"path": str(path.parent)}}).execute()  # fmt: skip
    assert _texts(fresh) == _texts(committed)

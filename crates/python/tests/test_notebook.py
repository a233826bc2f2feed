"""examples/python/quickstart.ipynb executes (so it cannot rot)."""
import nbformat
from nbclient import NotebookClient

from conftest import REPO


def test_quickstart_notebook_executes():
    nb = nbformat.read(REPO / "examples/python/quickstart.ipynb", as_version=4)
    NotebookClient(nb, timeout=600, kernel_name="python3",
                   resources={"metadata": {"path": str(REPO / "examples/python")}}).execute()
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])
              if o.output_type == "error"]
    assert not errors
    # The α–β filter's row is in the comparison table.
    last = nb.cells[-1].outputs[-1]["data"]["text/plain"]
    assert "alpha-beta" in last and "ins-ekf" in last

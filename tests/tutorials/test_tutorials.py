"""The tutorial notebooks run from top to bottom; each asserts the claims its text makes.

They are committed without outputs. The planning tutorial needs the core only; the others load
Drake (marked ``sim``).
"""

import glob
import os

import pytest

TUTORIALS = os.path.join(os.path.dirname(__file__), "..", "..", "tutorials")
NOTEBOOKS = sorted(glob.glob(os.path.join(TUTORIALS, "*.ipynb")))
#: Tutorials that need only the core.
CORE_TUTORIALS = {"01_planning.ipynb"}


def _run(path, monkeypatch):
    monkeypatch.setenv("JUPYTER_PLATFORM_DIRS", "1")
    import nbformat
    from nbclient import NotebookClient

    nb = nbformat.read(path, as_version=4)
    assert not any(c.get("outputs") for c in nb.cells if c.cell_type == "code"), "commit notebooks without outputs"
    assert sum("assert " in c.source for c in nb.cells if c.cell_type == "code") >= 3, "a tutorial checks its claims"
    NotebookClient(nb, timeout=600, kernel_name="python3",
                   resources={"metadata": {"path": os.path.dirname(path)}}).execute()
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs if o.output_type == "error"]
    assert not errors


@pytest.mark.parametrize("path", [p for p in NOTEBOOKS if os.path.basename(p) in CORE_TUTORIALS],
                         ids=os.path.basename)
def test_core_tutorial_runs_and_its_claims_hold(path, monkeypatch):
    _run(path, monkeypatch)


@pytest.mark.sim
@pytest.mark.parametrize("path", [p for p in NOTEBOOKS if os.path.basename(p) not in CORE_TUTORIALS],
                         ids=os.path.basename)
def test_drake_tutorial_runs_and_its_claims_hold(path, monkeypatch):
    _run(path, monkeypatch)


def test_the_tutorials_are_there():
    names = [os.path.basename(p) for p in NOTEBOOKS]
    assert names == ["01_planning.ipynb", "02_cell_and_camera.ipynb", "03_execution.ipynb",
                     "04_verification.ipynb", "05_suites.ipynb"], names

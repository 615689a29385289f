"""notebooks/explore.ipynb runs top to bottom on the tiny run it makes itself.

The notebook is executed with nbclient in a fresh kernel of *this* interpreter: the kernelspec
``python3`` of a venv may start ``python`` from PATH, which need not be this venv when it is
not activated, so the kernel's PATH starts with this interpreter's folder (and the last cell
checks the kernel's ``sys.prefix``).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import nbformat
from nbclient import NotebookClient

NOTEBOOK = Path(__file__).resolve().parents[1] / "notebooks" / "explore.ipynb"
CELL_TIMEOUT_S = 300


def _kernel_env(tmp_path: Path) -> dict[str, str]:
    env = dict(os.environ)
    env.pop("ANTJAX_RUN", None)  # the self-contained tiny run, not a user's run
    env["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), env.get("PATH", "")])
    env["TMPDIR"] = str(tmp_path)  # the tiny run and the GIF stay inside pytest's folder
    env.setdefault("MPLBACKEND", "Agg")
    return env


def _outputs(nb) -> tuple[set[str], str]:
    """(MIME types of all display outputs, all text the cells printed)."""
    mimes, text = set(), []
    for cell in nb.cells:
        for out in cell.get("outputs", []):
            if out.output_type == "stream":
                text.append(out.text)
            elif out.output_type in ("display_data", "execute_result"):
                mimes.update(out.data)
                text.append(out.data.get("text/plain", ""))
    return mimes, "".join(text)


def test_notebook_is_stored_clean():
    nb = nbformat.read(NOTEBOOK, as_version=4)
    nbformat.validate(nb)
    assert nb.nbformat == 4
    assert nb.cells[0].cell_type == "markdown" and "ANTJAX_RUN" in nb.cells[0].source
    for cell in nb.cells:
        if cell.cell_type == "code":
            assert cell.outputs == [] and cell.execution_count is None, "strip the outputs"


def test_notebook_executes(tmp_path):
    nb = nbformat.read(NOTEBOOK, as_version=4)
    nb.cells.append(nbformat.v4.new_code_cell("import sys; print('KERNEL_PREFIX=' + sys.prefix)"))
    work = tmp_path / "work"
    work.mkdir()
    client = NotebookClient(nb, timeout=CELL_TIMEOUT_S, kernel_name="python3",
                            resources={"metadata": {"path": str(work)}})
    client.execute(env=_kernel_env(tmp_path))  # raises CellExecutionError on any failing cell

    mimes, text = _outputs(nb)
    assert f"KERNEL_PREFIX={sys.prefix}" in text, "the kernel is not this interpreter"
    assert "image/png" in mimes  # fitness curves, snapshots, heat maps, tissue, robot counts
    assert "image/gif" in mimes  # the champion's episode
    assert "tiny run written to" in text
    assert "generations logged" in text
    assert "held-out scenario 0:" in text
    assert "behaviours triggered" in text
    for n in (1, 4, 8):
        assert f"{n:2d} robots: fitness " in text and "95% CI [" in text
    n_png = sum(out.output_type == "display_data" and "image/png" in out.data
                for cell in nb.cells for out in cell.get("outputs", []))
    assert n_png >= 5, f"expected 5 figures (curves, snapshots, heat maps, tissue, counts): {n_png}"
    assert not list(work.iterdir()), "the notebook wrote into its working directory"

"""notebooks/explore.ipynb runs top to bottom on the tiny run it makes itself.

The notebook is executed with nbclient in a fresh kernel of *this* interpreter: the kernelspec
``python3`` of a venv may start ``python`` from PATH, which need not be this venv when it is
not activated, so the kernel's PATH starts with this interpreter's folder (and the last cell
checks the kernel's ``sys.prefix``); the test reads back the values the cells computed,
not their printed text.
"""

from __future__ import annotations

import json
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


def _mimes(nb) -> set[str]:
    """MIME types of all display outputs of the executed notebook."""
    return {mime for cell in nb.cells for out in cell.get("outputs", [])
            if out.output_type in ("display_data", "execute_result") for mime in out.data}


def test_notebook_is_stored_clean():
    nb = nbformat.read(NOTEBOOK, as_version=4)
    nbformat.validate(nb)
    assert nb.nbformat == 4
    assert nb.cells[0].cell_type == "markdown" and "ANTJAX_RUN" in nb.cells[0].source
    for cell in nb.cells:
        if cell.cell_type == "code":
            assert cell.outputs == [] and cell.execution_count is None, "strip the outputs"


# Appended to the notebook: the values its cells computed, as one JSON line.
VALUES = """import json, sys
print("VALUES=" + json.dumps({
    "prefix": sys.prefix, "timesteps": int(T), "obs": list(obs.shape), "bits": list(bits.shape),
    "behaviours": len(BEHAVIOURS), "generations": [int(g) for g in metrics["generation"]],
    "best": [float(b) for b in metrics["best_fitness"]], "champion": int(champ.generation),
    "episode": {k: float(v) for k, v in episode.items()},
    "counts": {str(n): [r["fitness"]["mean"], *r["fitness"]["ci95"], r["scenarios"]]
               for n, r in results.items()}}))
"""


def test_notebook_executes(tmp_path):
    """Every cell runs in this interpreter's kernel on the self-contained tiny run (seed 1,
    3 generations of 8, 40 steps, 8 held-out scenarios), and what the cells computed is
    checked: the log's generations, a best fitness that never falls (elites are rescored
    on fixed scenarios), the champion's episode and its observation / behaviour arrays,
    and the evaluations at 1, 4 and 8 robots."""
    nb = nbformat.read(NOTEBOOK, as_version=4)
    nb.cells.append(nbformat.v4.new_code_cell(VALUES))
    work = tmp_path / "work"
    work.mkdir()
    client = NotebookClient(nb, timeout=CELL_TIMEOUT_S, kernel_name="python3",
                            resources={"metadata": {"path": str(work)}})
    client.execute(env=_kernel_env(tmp_path))  # raises CellExecutionError on any failing cell

    mimes = _mimes(nb)
    printed = "".join(o.get("text", "") for o in nb.cells[-1].outputs)
    v = json.loads(printed.strip().removeprefix("VALUES="))
    assert v["prefix"] == sys.prefix, "the kernel is not this interpreter"
    assert v["generations"] == [0, 1, 2, 3]
    assert all(b <= c for b, c in zip(v["best"], v["best"][1:], strict=False))
    assert v["champion"] in v["generations"]
    assert v["timesteps"] == 40 and v["obs"] == [40, 4, 41]
    assert v["bits"] == [40 * 4, v["behaviours"]]
    assert 0 <= v["episode"]["fitness"] <= 1 and v["episode"]["delivered"] >= 0
    assert sorted(v["counts"], key=int) == ["1", "4", "8"]
    for mean, lo, hi, scenarios in v["counts"].values():
        assert lo <= mean <= hi and 0 <= mean <= 1 and scenarios == 8  # a t interval
    assert "image/png" in mimes  # fitness curves, snapshots, heat maps, tissue, robot counts
    assert "image/gif" in mimes  # the champion's episode
    n_png = sum(out.output_type == "display_data" and "image/png" in out.data
                for cell in nb.cells for out in cell.get("outputs", []))
    assert n_png >= 5, f"expected 5 figures (curves, snapshots, heat maps, tissue, counts): {n_png}"
    assert not list(work.iterdir()), "the notebook wrote into its working directory"

"""Matplotlib figure of one tissue (SPEC §2): structure per layer, and one control step.

Top row, one panel per tissue layer: each alive site is a square coloured by kind (motor hidden,
motor output, decision) with its activation function's letter (D down, U up, T ditch, M mound)
and, for output neurons, its behaviour tag. Bottom row, for one input vector: the concentration
field ``c`` as a heat map, decision neurons that fire ringed in red, the active (non-inhibited)
motor region outlined in black and active motor neurons in state 1 dotted. The sensor layer
(layer 0) is drawn as an extra first column.
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from antjax.config import N_INPUTS, TissueConfig
from antjax.tissue import forward
from antjax.tissue.develop import develop, field_matrix
from antjax.tissue.genome import DECISION, MOTOR, Genome, snap_to_grid

FN_LETTERS = "DUTM"
KIND_COLOURS = {"hidden": "#9ecae1", "output": "#3182bd", "decision": "#fdae6b"}


def _config_for(genome: Genome, cfg: TissueConfig | None) -> TissueConfig:
    if cfg is not None:
        return cfg
    cfg = TissueConfig()
    if genome.alive.shape[-1] != cfg.n_sites:
        raise ValueError("pass cfg: the genome does not fit the default 8 x 8 x 3 lattice")
    return cfg


def tissue_figure(genome: Genome, inputs=None, cfg: TissueConfig | None = None) -> Figure:
    """Figure of ``genome`` (one, unbatched); with ``inputs`` bool[41] also its control step.

    Built without pyplot (no global backend state); display it in a notebook or ``savefig``.
    """
    cfg = _config_for(genome, cfg)
    nx, ny, nz = cfg.lattice
    g = {k: np.asarray(v) for k, v in genome.to_dict().items()}
    rows = 1 if inputs is None else 2
    title = ("light blue: hidden motor, dark blue: output motor (tag below), orange: decision "
             "(radius below); letters: D down, U up, T ditch, M mound")
    fig = Figure(figsize=(3.0 * (nz + 1), 3.4 * rows + 0.4))
    axes = fig.subplots(rows, nz + 1, squeeze=False)
    xyz = np.stack([np.arange(nx * ny * nz) % nx, (np.arange(nx * ny * nz) // nx) % ny,
                    np.arange(nx * ny * nz) // (nx * ny)], axis=1)
    sensor = np.zeros(nx * ny)
    if inputs is not None:
        sensor[:N_INPUTS] = np.asarray(inputs, dtype=float)
    for r in range(rows):
        ax = axes[r, 0]
        ax.imshow(sensor.reshape(ny, nx), cmap="Greys", vmin=0, vmax=1, origin="upper")
        ax.set_title("layer 0 (sensors)" if inputs is not None else "layer 0 (sensor positions)")
        for i in range(N_INPUTS):
            ax.text(i % nx, i // nx, str(i), ha="center", va="center", fontsize=5, color="tab:red")

    for z in range(nz):
        ax = axes[0, z + 1]
        ax.set_title(f"layer {z + 1}: kind / fn / tag")
        for s in np.nonzero((xyz[:, 2] == z) & g["alive"])[0]:
            x, y = xyz[s, 0], xyz[s, 1]
            kind = ("decision" if g["kind"][s] == DECISION
                    else "output" if g["tag"][s] >= 0 else "hidden")
            ax.add_patch(Rectangle((x - 0.45, y - 0.45), 0.9, 0.9, color=KIND_COLOURS[kind]))
            label = FN_LETTERS[g["fn"][s]]
            if kind == "output":
                label += f"\n{g['tag'][s]}"
            if kind == "decision":
                label += f"\nr{g['radius'][s]}"
            ax.text(x, y, label, ha="center", va="center", fontsize=6)

    if inputs is not None:
        ph = develop(genome, cfg)
        t = forward.trace(ph, jnp.asarray(inputs))
        is_dec = genome.alive & (genome.kind == DECISION)
        (slots,) = jnp.nonzero(is_dec, size=cfg.max_decision, fill_value=0)
        full_field = field_matrix(snap_to_grid(genome), cfg, slots, ph.dec_valid)
        c = np.asarray(full_field @ t["d"].astype(jnp.float32))
        active, state = np.asarray(t["active"]), np.asarray(t["state"])
        fired = np.zeros(nx * ny * nz, bool)
        fired[np.asarray(ph.dec_site)[np.asarray(t["d"])]] = True
        vmax = max(float(c.max()), 1e-9)
        for z in range(nz):
            ax = axes[1, z + 1]
            layer = xyz[:, 2] == z
            ax.imshow(c[layer].reshape(ny, nx), cmap="viridis", vmin=0, vmax=vmax,
                      origin="upper")
            ax.set_title(f"layer {z + 1}: concentration")
            for s in np.nonzero(layer & active)[0]:
                ax.add_patch(Rectangle((xyz[s, 0] - 0.5, xyz[s, 1] - 0.5), 1, 1, fill=False,
                                       edgecolor="black", linewidth=1.5))
                if state[s]:
                    ax.plot(xyz[s, 0], xyz[s, 1], "w.", markersize=6)
            for s in np.nonzero(layer & fired)[0]:
                ax.plot(xyz[s, 0], xyz[s, 1], "o", mfc="none", mec="red", markersize=9)
            for s in np.nonzero(layer & g["alive"] & (g["kind"] == MOTOR) & ~active)[0]:
                ax.plot(xyz[s, 0], xyz[s, 1], "x", color="grey", markersize=3)
        bits = np.nonzero(np.asarray(t["bits"]))[0].tolist()
        title = f"{title}\ntriggered behaviours: {bits}; red rings: firing decision neurons; " \
                "black boxes: active motor region (white dot: state 1); grey x: inhibited"
    fig.suptitle(title, fontsize=8)

    for ax in axes.flat:
        ax.set_xlim(-0.5, nx - 0.5)
        ax.set_ylim(ny - 0.5, -0.5)
        ax.set_aspect("equal")
        ax.set_xticks(range(nx))
        ax.set_yticks(range(ny))
        ax.tick_params(labelsize=6)
    fig.tight_layout()
    return fig

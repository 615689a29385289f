"""Co-evolution of task cues (the paper's title): a controller genome plus a cue layout.

``CuedController`` wraps any GA controller (ANT, FC, PC): its genome is a ``CuedGenome``, the
inner controller's genome together with the cue genes, and every protocol method delegates the
controller part to the inner controller. ``world(params, genome)`` gives the world that genome
is scored in: ``params`` with the floor repainted from the cue genes and the beacon moved.

Cue genes [decision; the paper names the cues but not their encoding]:

- ``beacon`` int32[2]: the beacon's grid vertex (x, y), in the box of vertices
  [x0 − m, x1 + m] × [y0 − m, y1 + m] around the dumping area (``dump_box`` x0, y0, x1, y1;
  m = ``cues.beacon_margin``), clipped to the grid's vertices 0..W × 0..H.
- ``max_lines`` line slots per axis: ``cols`` int32[L] in 1..W−2 with on-bits ``col_on``
  bool[L], ``rows`` int32[L] in 1..H−2 with ``row_on``. The BLUE lines of the on slots are
  painted as template lines are (SPEC §6.1: not on the perimeter ring, not in the dumping area);
  two on slots at one position paint one line. The cue genes replace ``world.beacon`` and
  ``world.partitions`` (the lines are painted on the line-free layout).

Operators:

- init: the inner genome from the key itself (so a cued run starts from the same controllers as
  the plain run with that seed), the cue genes from ``fold_in(key, CUE_STREAM)``: the beacon
  uniform in its box, line positions uniform in their range, each slot on with probability ½
  (``cues.init = "random"``). With ``cues.layout_seed`` ≥ 0 they come from that seed instead,
  so the whole population starts from one random layout (with ``p_mutation`` 0 it never
  changes: the fixed-random-layout control). ``cues.init = "designed"`` starts every genome
  from the world's designed cues: the beacon at ``world.beacon``, the first slots of each axis
  on at the partition lines of ``world.partitions``, the other slots off (random positions).
- mutate: the inner mutation, then each cue gene (beacon x, beacon y, every line position,
  every on-bit) with probability ``cues.p_mutation``: a position moves by a step uniform in
  {−2, −1, +1, +2}, clipped to its range; an on-bit flips.
- crossover: the inner crossover, then uniform crossover over cue units: the beacon is one
  unit, each line slot (position and on-bit) is one; each unit comes from either parent with
  probability ½.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from antjax.config import CueConfig, WorldConfig
from antjax.controllers.packing import Packed
from antjax.controllers.protocol import Controller, Phenotype
from antjax.draws import randint_u, uniforms
from antjax.world import layout
from antjax.world.state import WorldParams

CUE_STREAM = 0x637565  # fold_in tag of the cue genes' randomness ("cue")
_STEPS = np.array([-2, -1, 1, 2], np.int32)


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class CuedGenome:
    """An inner controller genome plus a cue layout (shapes for one genome; L = max_lines).

    controller: the inner genome · beacon int32[2] vertex (x, y) · cols int32[L] · col_on
    bool[L] · rows int32[L] · row_on bool[L].
    """

    controller: Any
    beacon: jax.Array
    cols: jax.Array
    col_on: jax.Array
    rows: jax.Array
    row_on: jax.Array


@dataclass(frozen=True)
class CuedController(Controller):
    """``inner`` evolved together with a cue layout on a ``width × height`` grid whose dumping
    area is ``dump_box`` (x0, y0, x1, y1, end exclusive). Static and hashable like every
    controller; see the module docstring for the genes and operators."""

    inner: Controller
    cues: CueConfig
    width: int
    height: int
    dump_box: tuple[int, int, int, int]
    designed: tuple = ((0, 0), (), ())  # the world's beacon vertex, line columns, line rows

    @classmethod
    def for_world(cls, inner: Controller, cues: CueConfig, world: WorldConfig) -> CuedController:
        """The cued ``inner`` controller for the geometry and designed cues of ``world``."""
        (ox, oy), s = world.dump_origin, world.dump_size
        cols, rows = layout.partition_lines(world.width, world.height, world.partitions)
        return cls(inner, cues, world.width, world.height, (ox, oy, ox + s, oy + s),
                   (tuple(world.beacon_vertex), tuple(cols), tuple(rows)))

    # -- cue geometry -------------------------------------------------------------------------

    @property
    def beacon_box(self) -> tuple[tuple[int, int], tuple[int, int]]:
        """((x_lo, x_hi), (y_lo, y_hi)), inclusive ranges of the beacon vertex."""
        x0, y0, x1, y1 = self.dump_box
        m = self.cues.beacon_margin
        return (max(0, x0 - m), min(self.width, x1 + m)), (max(0, y0 - m), min(self.height, y1 + m))

    def _ranges(self) -> dict[str, tuple[int, int]]:
        """Inclusive range of every position gene."""
        (bx, by) = self.beacon_box
        return {"beacon_x": bx, "beacon_y": by, "cols": (1, self.width - 2),
                "rows": (1, self.height - 2)}

    def _shapes(self) -> dict[str, tuple[int, ...]]:
        n = self.cues.max_lines
        return {"beacon_x": (), "beacon_y": (), "cols": (n,), "rows": (n,), "col_on": (n,),
                "row_on": (n,)}

    @staticmethod
    def _positions(genome: CuedGenome) -> dict[str, jax.Array]:
        return {"beacon_x": genome.beacon[0], "beacon_y": genome.beacon[1], "cols": genome.cols,
                "rows": genome.rows}

    @staticmethod
    def _from_genes(controller, g: dict[str, jax.Array]) -> CuedGenome:
        return CuedGenome(controller=controller,
                          beacon=jnp.stack([g["beacon_x"], g["beacon_y"]]).astype(jnp.int32),
                          cols=g["cols"].astype(jnp.int32), col_on=g["col_on"],
                          rows=g["rows"].astype(jnp.int32), row_on=g["row_on"])

    @property
    def has_own_world(self) -> bool:
        return True

    def world(self, params: WorldParams, genome: CuedGenome) -> WorldParams:
        """``params`` with the floor colours painted from the cue genes and the beacon moved
        to the genome's vertex (every other value, ``beacon_on`` included, kept)."""
        if (params.width, params.height) != (self.width, self.height):
            raise ValueError(f"world is {params.width} x {params.height}, the cue genes are for "
                             f"{self.width} x {self.height}")
        x0, y0, x1, _ = self.dump_box
        colour = layout.paint_lines(
            self.width, self.height, (x0, y0), x1 - x0,
            layout.line_mask(genome.cols, genome.col_on, self.width),
            layout.line_mask(genome.rows, genome.row_on, self.height))
        return dataclasses.replace(params, colour=colour, beacon=genome.beacon.astype(jnp.int32))

    def cue_layout(self, genome: CuedGenome) -> dict[str, Any]:
        """The cue layout of one genome in plain Python: beacon vertex and the distinct
        columns / rows of the lines in use (sorted)."""
        g = jax.tree_util.tree_map(np.asarray, genome)
        return {"beacon": [int(v) for v in g.beacon],
                "columns": sorted({int(c) for c, on in zip(g.cols, g.col_on, strict=True) if on}),
                "rows": sorted({int(r) for r, on in zip(g.rows, g.row_on, strict=True) if on})}

    # -- the controller protocol --------------------------------------------------------------

    @property
    def n_behaviours(self) -> int:
        return self.inner.n_behaviours

    def init(self, key: jax.Array) -> CuedGenome:
        seed = self.cues.layout_seed
        cue_key = jax.random.key(seed) if seed >= 0 else key
        u = uniforms(jax.random.fold_in(cue_key, CUE_STREAM), self._shapes())
        genes = {name: randint_u(u[name], lo, hi + 1) for name, (lo, hi) in self._ranges().items()}
        genes |= {name: u[name] < 0.5 for name in ("col_on", "row_on")}
        if self.cues.init == "designed":
            genes |= self._designed_genes(genes)
        return self._from_genes(self.inner.init(key), genes)

    def _designed_genes(self, genes: dict[str, jax.Array]) -> dict[str, jax.Array]:
        """The cue genes of the world's designed layout (the unused slots keep the random
        positions in ``genes``, switched off)."""
        (bx, by), cols, rows = self.designed
        out = {"beacon_x": jnp.int32(bx), "beacon_y": jnp.int32(by)}
        for name, lines in (("cols", cols), ("rows", rows)):
            k = len(lines)
            out[name] = genes[name].at[:k].set(jnp.asarray(lines, jnp.int32))
            out[name[:-1] + "_on"] = jnp.arange(self.cues.max_lines) < k
        return out

    def develop(self, genome: CuedGenome) -> Phenotype:
        return self.inner.develop(genome.controller)

    def act(self, phenotype: Phenotype, inputs: jax.Array) -> jax.Array:
        return self.inner.act(phenotype, inputs)

    def act_population(self, phenotypes: Phenotype, inputs: jax.Array,
                       form: str | None = None) -> jax.Array:
        return self.inner.act_population(phenotypes, inputs, form)

    def behaviour_order(self, genome: CuedGenome) -> jax.Array:
        return self.inner.behaviour_order(genome.controller)

    @property
    def native_kind(self) -> str | None:
        return self.inner.native_kind

    def native_pack(self, phenotypes: Phenotype) -> Packed:
        return self.inner.native_pack(phenotypes)

    def mutate(self, key: jax.Array, genome: CuedGenome) -> CuedGenome:
        shapes = self._shapes()
        ranges = self._ranges()
        u = uniforms(jax.random.fold_in(key, CUE_STREAM),
                     {**{f"hit_{n}": s for n, s in shapes.items()},
                      **{f"step_{n}": shapes[n] for n in ranges}})
        p = self.cues.p_mutation
        genes = {}
        for name, x in self._positions(genome).items():
            lo, hi = ranges[name]
            moved = jnp.clip(x + jnp.asarray(_STEPS)[randint_u(u[f"step_{name}"], 0, 4)], lo, hi)
            genes[name] = jnp.where(u[f"hit_{name}"] < p, moved, x)
        for name in ("col_on", "row_on"):
            bit = getattr(genome, name)
            genes[name] = bit ^ (u[f"hit_{name}"] < p)
        return self._from_genes(self.inner.mutate(key, genome.controller), genes)

    def crossover(self, key: jax.Array, a: CuedGenome, b: CuedGenome) -> CuedGenome:
        n = self.cues.max_lines
        u = uniforms(jax.random.fold_in(key, CUE_STREAM), {"beacon": (), "cols": (n,),
                                                           "rows": (n,)})
        take = {"beacon": u["beacon"] < 0.5, "cols": u["cols"] < 0.5, "col_on": u["cols"] < 0.5,
                "rows": u["rows"] < 0.5, "row_on": u["rows"] < 0.5}
        pick = {name: jnp.where(sel, getattr(b, name), getattr(a, name))
                for name, sel in take.items()}
        return CuedGenome(controller=self.inner.crossover(key, a.controller, b.controller),
                          **pick)

    @property
    def grid_genes(self) -> bool:
        return self.inner.grid_genes

    def describe(self, genome: CuedGenome) -> dict[str, jax.Array]:
        lines = jnp.sum(genome.col_on) + jnp.sum(genome.row_on)
        return {**self.inner.describe(genome.controller), "lines": lines.astype(jnp.int32),
                "beacon_x": genome.beacon[0].astype(jnp.int32),
                "beacon_y": genome.beacon[1].astype(jnp.int32)}


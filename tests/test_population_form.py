"""``act_population``'s two layouts (``controllers.protocol.population_form``): ``lax.map``
over individuals (CPU) and one batched call (accelerators) give identical bits, for every
controller kind that has both, each form forced on this CPU; the backend picks the form."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from antjax.config import N_INPUTS, TissueConfig
from antjax.controllers import protocol
from antjax.controllers.ant import ANTController
from antjax.controllers.fixed import FCController, FixedConfig, PCController

P = 6
KINDS = {"ant": ANTController(TissueConfig(), 12), "fc": FCController(FixedConfig(), 12),
         "pc": PCController(FixedConfig(), 12)}


def _phenotypes(c):
    """P developed genomes, mutated a few rounds so that their sizes differ."""
    keys = jax.random.split(jax.random.key(7), (5, P))
    pop = jax.vmap(c.init)(keys[0])
    for k in keys[1:]:
        pop = jax.vmap(c.mutate)(k, pop)
    return jax.vmap(c.develop)(pop)


@pytest.mark.parametrize("kind", sorted(KINDS))
def test_map_and_vmap_give_the_same_bits(kind):
    c = KINDS[kind]
    ph = jax.jit(_phenotypes, static_argnums=0)(c)
    k_d, k_b = jax.random.split(jax.random.key(1))
    density = jax.random.uniform(k_d, (P, 3, 4, 1), minval=0.05, maxval=0.95)
    inputs = (jax.random.uniform(k_b, (P, 3, 4, N_INPUTS)) < density).astype(jnp.uint8)
    by_form = {form: np.asarray(jax.jit(lambda p, i, f=form: c.act_population(p, i, f))(
        ph, inputs)) for form in protocol.POPULATION_FORMS}
    one_by_one = np.stack([np.asarray(jax.jit(c.act)(
        jax.tree_util.tree_map(lambda a, i=i: a[i], ph), inputs[i])) for i in range(P)])
    assert by_form["map"].shape == (P, 3, 4, 12) and 0 < by_form["map"].mean() < 1
    np.testing.assert_array_equal(by_form["map"], one_by_one)
    np.testing.assert_array_equal(by_form["vmap"], one_by_one)


@pytest.mark.parametrize(("backend", "form"), [("cpu", "map"), ("gpu", "vmap"),
                                               ("tpu", "vmap")])
def test_the_backend_picks_the_form(monkeypatch, backend, form):
    monkeypatch.setattr(jax, "default_backend", lambda: backend)
    assert protocol.population_form() == form


def test_an_unknown_form_is_refused():
    with pytest.raises(ValueError, match="form = 'scan' is not allowed"):
        protocol.over_population(lambda p, i: i, jnp.zeros(2), jnp.zeros((2, 3)), "scan")

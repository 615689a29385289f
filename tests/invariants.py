"""Shared test assertions: rollout invariants of the world and bit-for-bit pytree equality.

* :func:`assert_rollout_invariants` — on every state of a trajectory (any leading batch / time
  axes): units conserved, no negative pile, loads within the scoop, robots inside the grid and
  never overlapping, relay tracking consistent (relayed units are hand-offs and deliveries);
  optionally finite, in-range episode metrics.
* :func:`assert_trees_equal` — two pytrees equal bit for bit (structure, dtypes, shapes, bytes;
  PRNG keys by implementation and key data); a failure names the first differing leaf path.

Both raise ``AssertionError`` with a message that says where (leaf path, batch index).
"""

from __future__ import annotations

import jax
import numpy as np

from antjax.world.state import state_dict


def _first(bad: np.ndarray) -> tuple[int, ...]:
    return tuple(int(i) for i in np.argwhere(bad)[0])


def assert_rollout_invariants(traj, *, width: int, height: int, n_resources: int | None = None,
                              capacity: int | None = None, metrics: dict | None = None) -> None:
    """Check the world's invariants on every state of ``traj``.

    ``traj``: a ``WorldState`` or its ``state_dict``, with any leading axes (e.g. [episodes,
    T + 1]). ``n_resources``: the units of every episode (default: each state's
    ``total_units``). ``capacity``: the scoop size, if loads are to be checked against it.
    ``metrics``: episode metrics (dict of arrays) that must be finite, fitness in [0, 1] and
    ratios and counts ≥ 0. The relay checks (a relay load within the load, none and no origin
    when empty, relayed ≤ hand-offs and ≤ delivered) assume episodes that start with no relay
    loads and zero counters, as ``reset`` gives.
    """
    t = traj if isinstance(traj, dict) else state_dict(traj)
    res, carried, pos = (np.asarray(t[k]) for k in ("resources", "carried", "pos"))
    total = res.sum(axis=(-2, -1)) + carried.sum(axis=-1)
    want = np.asarray(t["total_units"]) if n_resources is None else n_resources
    bad = total != want
    assert not bad.any(), f"units not conserved at state {_first(bad)}: {total[bad][0]} units"
    assert (res >= 0).all(), f"negative pile at {_first(res < 0)}"
    assert (carried >= 0).all(), f"negative load at {_first(carried < 0)}"
    if capacity is not None:
        assert (carried <= capacity).all(), f"load over capacity at {_first(carried > capacity)}"
    x, y = pos[..., 0], pos[..., 1]
    outside = (x < 0) | (x > width - 2) | (y < 0) | (y > height - 2)
    assert not outside.any(), f"robot block outside the grid at {_first(outside)}"
    n = pos.shape[-2]
    d = np.abs(pos[..., :, None, :] - pos[..., None, :, :]).max(-1)  # [..., N, N]
    overlap = (d < 2) & ~np.eye(n, dtype=bool)
    assert not overlap.any(), f"robots overlap at (state..., robot, robot) {_first(overlap)}"
    _assert_relay_invariants(t)
    if metrics is not None:
        for name, value in metrics.items():
            v = np.asarray(value, np.float64)
            assert np.isfinite(v).all(), f"metric {name} not finite at {_first(~np.isfinite(v))}"
            assert (v >= 0).all(), f"metric {name} negative at {_first(v < 0)}"
        f = np.asarray(metrics["fitness"])
        assert (f <= 1).all(), f"fitness above 1 at {_first(f > 1)}"


def _assert_relay_invariants(t: dict) -> None:
    """The relay tracking of docs/decisions.md on every state of a state dict ``t``."""
    carried, relay_load, load_from = (np.asarray(t[k]) for k in
                                      ("carried", "relay_load", "load_from"))
    bad = (relay_load < 0) | (relay_load > carried)
    assert not bad.any(), f"relay load outside [0, load] at {_first(bad)}"
    bad = (carried == 0) & ((load_from != -1) | (relay_load != 0))
    assert not bad.any(), f"an empty robot keeps a load origin or relay load at {_first(bad)}"
    relayed = np.asarray(t["relayed"])
    for bound in ("handoffs", "delivered"):
        bad = relayed > np.asarray(t[bound])
        assert not bad.any(), f"more relayed units than {bound} at state {_first(bad)}"


def _leaf(x):
    x = np.asarray(x) if not isinstance(x, jax.Array) else x
    if jax.dtypes.issubdtype(x.dtype, jax.dtypes.prng_key):
        return str(jax.random.key_impl(x)), np.asarray(jax.random.key_data(x))
    return None, np.asarray(x)


def assert_trees_equal(a, b, what: str = "trees") -> None:
    """``a`` and ``b`` are the same pytree bit for bit; else name the first differing leaf."""
    la, ta = jax.tree_util.tree_flatten_with_path(a)
    lb, tb = jax.tree_util.tree_flatten_with_path(b)
    assert ta == tb, f"{what}: tree structures differ:\n  {ta}\n  {tb}"
    for (path, x), (_, y) in zip(la, lb, strict=True):
        name = jax.tree_util.keystr(path) or "(root)"
        (ia, xa), (ib, yb) = _leaf(x), _leaf(y)
        assert ia == ib, f"{what}: leaf {name}: PRNG implementations {ia} vs {ib}"
        assert xa.dtype == yb.dtype and xa.shape == yb.shape, (
            f"{what}: leaf {name}: {xa.dtype}{list(xa.shape)} vs {yb.dtype}{list(yb.shape)}")
        if xa.tobytes() != yb.tobytes():
            xs, ys = xa.reshape(-1), yb.reshape(-1)
            k = next(i for i in range(xs.size) if xs[i:i + 1].tobytes() != ys[i:i + 1].tobytes())
            where = np.unravel_index(k, xa.shape) if xa.shape else ()
            at = tuple(int(i) for i in where)
            raise AssertionError(f"{what}: leaf {name} differs first at index {at}: "
                                 f"{xs[k].item()!r} vs {ys[k].item()!r}")

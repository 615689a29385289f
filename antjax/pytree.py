"""Helpers for pytree dataclasses (``jax.tree_util.register_dataclass``)."""

from __future__ import annotations

from dataclasses import field


def static_field(**kw):
    """A dataclass field that is static pytree metadata (part of the treedef, not a leaf)."""
    return field(metadata=dict(static=True), **kw)

"""Scoring engines (``evaluation.engine``): ``choose`` picks one, ``native`` and ``kernels``
are the numba CPU engine; the JAX engine is the world's own ``lax.scan`` (``evolve.evaluate``).
"""

"""The native CPU engine's numba kernels, split by concern: ``world`` (the world buffer,
``sense``, ``act``), ``control`` (the evolved controllers' control steps and the memo table),
``designer`` (the hand-designed controllers), ``driver`` (the parallel episode loop), and
``cache`` (numba's on-disk cache stamped with one digest of all their sources, so no kernel
ever runs stale machine code after an edit to a file it depends on)."""

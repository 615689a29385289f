"""antjax: Artificial Neural Tissue controllers for teams of mining robots, evolved with JAX.

Importing the package turns on JAX's persistent compilation cache in the user's cache folder
(``antjax.compilation_cache``; ``ANTJAX_COMPILATION_CACHE=off`` turns it off).
"""

from antjax import startup as _startup

_startup.defer_interrupts()  # Ctrl-C while the command line imports JAX: one line, later

from antjax import compilation_cache as _compilation_cache  # noqa: E402  (imports JAX)

_compilation_cache.enable()

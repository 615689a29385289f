"""``python -m antjax`` and the ``antjax`` command: the CLI, with Ctrl-C while it is still
importing (JAX takes seconds) ending in one line and exit status 130, not a traceback
(:mod:`antjax.startup`)."""

import sys

from antjax import startup


def entry() -> None:
    from antjax.cli import main

    startup.started()
    sys.exit(main())


if __name__ == "__main__":
    entry()

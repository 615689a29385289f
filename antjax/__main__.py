"""``python -m antjax`` and the ``antjax`` command: the CLI, with Ctrl-C while it is still
importing (JAX takes seconds) ending in one line and exit status 130, not a traceback."""

import sys


def entry() -> None:
    try:
        from antjax.cli import main
    except KeyboardInterrupt:
        print("antjax: interrupted while starting", file=sys.stderr)
        sys.exit(130)
    sys.exit(main())


if __name__ == "__main__":
    entry()

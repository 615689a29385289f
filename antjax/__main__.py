"""``python -m antjax`` is the ``antjax`` command."""

import sys

from antjax.cli import main

sys.exit(main())

"""``python -m bundledna``: the command line, as the ``bundledna`` script runs it."""

import sys

from bundledna.cli import main

sys.exit(main())

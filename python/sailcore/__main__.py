"""``python -m sailcore``: the command line (sailcore.cli)."""

import sys

from .cli import main

sys.exit(main())

"""``python -m ss2d_env`` = the ``ss2d`` command."""

import sys

from .cli import main

sys.exit(main())

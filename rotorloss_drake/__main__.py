"""``python -m rotorloss_drake``: the ``rotorloss`` command line."""

import sys

from .cli import main

sys.exit(main())

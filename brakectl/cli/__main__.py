"""``python -m brakectl.cli ...``: the same command line as the ``brakectl`` script."""

import sys

from brakectl.cli import main

sys.exit(main())

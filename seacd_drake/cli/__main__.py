"""``python -m seacd_drake.cli``: the ``seacd`` command."""

import sys

from seacd_drake.cli.main import main

sys.exit(main())

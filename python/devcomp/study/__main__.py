"""`python -m devcomp.study`: the command `devcomp.cli.study` (also `devcomp study`)."""

import sys

from ..cli.study import entry

sys.exit(entry())

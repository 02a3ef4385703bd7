"""`python -m devcomp.replay`: the command `devcomp.cli.replay` (also `devcomp replay`)."""

import sys

from ..cli.replay import entry

sys.exit(entry())

"""The ``shoal`` command line: one module per command, all above every other layer.

Exit codes (:mod:`shoal.cli.exits`): 0 success, 1 a run of a sweep or comparison failed or an output could
not be written, 2 bad input (nothing is written), 3 a run diverged, 70 an internal error, 130 interrupted.
"""

import sys

from shoal.cli.exits import BAD_INPUT, DIVERGED, INTERNAL, INTERRUPTED, RUN_FAILED, ignore_further_interrupts

try:  # the command modules take a second or so to import: a Ctrl-C meanwhile ends as one during a command
    from shoal.cli.main import main, parser
except KeyboardInterrupt:
    ignore_further_interrupts()
    print("interrupted", file=sys.stderr)
    raise SystemExit(INTERRUPTED) from None

__all__ = ["BAD_INPUT", "DIVERGED", "INTERNAL", "INTERRUPTED", "RUN_FAILED", "main", "parser"]

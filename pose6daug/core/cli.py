"""One runner for every command line of the package (each rule runs one): the same logging, and the same answer to
bad input.

A module's ``main(argv)`` parses its arguments and does its work, raising on bad input; its
``if __name__ == "__main__"`` block is ``sys.exit(cli.run(main))``.  :func:`run` sets up logging (time, logger,
level, message, on stderr, which the rule's log captures) and turns the errors that mean *the input is wrong* --
``ValueError`` (``ConfigError`` and JSON errors included) or a missing file --
into one line ``error: <message>`` and exit status 2, without a traceback.  Anything else (a ``KeyError``
included: a missing field is reported as a ``ValueError`` naming it) is a defect of the code and keeps its
traceback (exit status 1).  Outputs are written atomically by the stages, so nothing is left behind
either way.
"""

from __future__ import annotations

import logging
import sys
from collections.abc import Callable, Sequence

LOG_FORMAT = "%(asctime)s %(name)s %(levelname)s %(message)s"
BAD_INPUT = (ValueError, FileNotFoundError, NotADirectoryError, IsADirectoryError)
EXIT_BAD_INPUT = 2


def run(main: Callable[[Sequence[str] | None], int | None], argv: Sequence[str] | None = None) -> int:
    """Run ``main(argv)`` with the package's logging; its return value (None: 0) is the exit status, bad input's
    is 2 with the message on stderr."""
    logging.basicConfig(level=logging.INFO, format=LOG_FORMAT)
    # PyOpenGL's own warnings, not its note that its optional accelerator is absent
    logging.getLogger("OpenGL").setLevel(logging.WARNING)
    try:
        return int(main(argv) or 0)
    except BAD_INPUT as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT

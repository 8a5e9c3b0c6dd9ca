"""Rule ``quality``: ``python -m pose6daug.quality --episode ... --method ...`` (see :mod:`pose6daug.quality.evaluate`)."""

import sys

from pose6daug.core import cli
from pose6daug.quality.evaluate import main

if __name__ == "__main__":
    sys.exit(cli.run(main))

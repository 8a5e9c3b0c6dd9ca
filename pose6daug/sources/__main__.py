"""Make one episode with the importer of its source kind (rule ``import_episode``): ``python -m pose6daug.sources
<kind> --spec JSON --out DIR`` runs the ``main`` of the kind's module in :data:`pose6daug.sources.registry.SOURCES`
with the same arguments.

    python -m pose6daug.sources hdf5 --spec '{"episode": "lift0", "hdf5": "demos/lift.hdf5", "demo": "demo_1"}' \\
        --out results/episodes/lift0
"""

from __future__ import annotations

import importlib
import sys

from pose6daug.core import cli
from pose6daug.sources.registry import SOURCES, get_source


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0].startswith("-"):
        print(__doc__.strip(), f"\nkinds: {', '.join(SOURCES)}", sep="\n", file=sys.stderr)
        return cli.EXIT_BAD_INPUT
    module = importlib.import_module(get_source(argv[0]).module)
    return module.main(argv[1:])


if __name__ == "__main__":
    sys.exit(cli.run(main))

"""``python -m swarmpath``: the command line (:func:`swarmpath.cli.main`)."""

import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())

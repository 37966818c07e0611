"""``python -m spacerobot.sim``: the simulation command (``spacerobot.cli.sim``)."""

import sys

from spacerobot.cli.sim import main

if __name__ == "__main__":
    sys.exit(main())

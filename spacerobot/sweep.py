"""``python -m spacerobot.sweep``: the sweep command (``spacerobot.cli.sweep``)."""

import sys

from spacerobot.cli.sweep import main

if __name__ == "__main__":
    sys.exit(main())

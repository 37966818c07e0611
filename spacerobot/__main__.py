"""``python -m spacerobot``: model summary."""

import sys

from spacerobot.cli.summary import main

sys.exit(main())

"""``python -m derive --modes N ... --out generated``: regenerate the kernels."""

import sys

from .generate import main

sys.exit(main())

"""``python -m drakevia``: the command line."""

import sys

from drakevia.cli import main

sys.exit(main())

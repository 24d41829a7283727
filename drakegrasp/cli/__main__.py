"""``python -m drakegrasp.cli``: the drakegrasp command."""

import sys

from drakegrasp.cli import main

sys.exit(main())

"""`python -m flocke` runs the command line."""

import sys

from flocke.cli import main

sys.exit(main())

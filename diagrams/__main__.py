"""``python -m basesense.diagrams``: the basesense command line."""

import sys

from basesense.diagrams.cli import main

sys.exit(main())

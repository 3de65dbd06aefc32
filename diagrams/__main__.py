"""``python -m diagrams``: the basesense command line."""

import sys

from diagrams.cli import main

sys.exit(main())

"""How the library is being run: the one place that reads the test suite's switch.

The tests execute every notebook with ``BASESENSE_SHORT=1`` (``tests/test_notebooks.py``):
notebooks then use short horizons and reduced grids. A notebook asks ``running_as_test()``
instead of reading the environment itself.

Examples:
    >>> import os
    >>> from basesense.diagrams.analysis.runtime import SHORT_ENV, running_as_test
    >>> os.environ[SHORT_ENV] = "1"
    >>> running_as_test()
    True
    >>> del os.environ[SHORT_ENV]
"""

import os

#: The environment variable the test suite sets.
SHORT_ENV = "BASESENSE_SHORT"


def running_as_test() -> bool:
    """True under the test suite (short horizons, reduced grids)."""
    return os.environ.get(SHORT_ENV, "") == "1"

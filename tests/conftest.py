"""The suite's set-up: a temporary folder of its own, and the heaviest modules first.

The temporary folder: the library caches holder meshes, tool-change states and calibrations in the system's
temporary folder. The suite points that at a folder made for the run (``BASESENSE_SUITE_TMP``, inherited by the
parallel workers that pytest-xdist starts, by notebook kernels and by sweep workers), so every run computes them
with the code under test (a cache left by another version is never read) and the run's processes share them: a
calibration that a test and notebook 02 both need runs once. The process that made the folder removes it.

The order: ``make test`` runs the suite on every core (pytest-xdist, one module to a worker: a module's fixtures
are built once). Modules are handed out in collection order, so the longest (measured: each takes minutes) go
first and the many short ones fill the gaps at the end.
"""

import os
import shutil
import tempfile

os.environ.setdefault("MPLBACKEND", "Agg")

_MADE_HERE = "BASESENSE_SUITE_TMP" not in os.environ
if _MADE_HERE:
    os.environ["BASESENSE_SUITE_TMP"] = tempfile.mkdtemp(prefix="basesense-tests-")
os.environ["TMPDIR"] = os.environ["BASESENSE_SUITE_TMP"]
tempfile.tempdir = None  # read TMPDIR again

#: Modules by their measured time on this 2-core machine, the longest first (the rest keep their order after them).
HEAVY_FIRST = (
    "test_calibration.py",
    "test_tracking.py",
    "test_notebooks.py",
    "test_static_base_wrench.py",
    "test_stiff_contact_stability.py",
    "test_insertion.py",
    "test_sweep.py",
    "test_insertion_tilt.py",
)


def pytest_collection_modifyitems(config, items):
    rank = {name: k for k, name in enumerate(HEAVY_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(HEAVY_FIRST)))


def pytest_unconfigure(config):
    if _MADE_HERE:
        shutil.rmtree(os.environ["BASESENSE_SUITE_TMP"], ignore_errors=True)

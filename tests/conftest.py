"""The suite's set-up: a temporary folder of its own, the heaviest modules first, every saved figure checked.

The temporary folder: the library caches holder meshes, tool-change states and calibrations in the system's
temporary folder. The suite points that at a folder made for the run (``BASESENSE_SUITE_TMP``, inherited by the
parallel workers that pytest-xdist starts, by notebook kernels and by sweep workers), so every run computes them
with the code under test (a cache left by another version is never read) and the run's processes share them: a
calibration that a test and notebook 02 both need runs once. The process that made the folder removes it.

The order: ``make test`` runs the suite on every core (pytest-xdist, ``--dist loadgroup``: a module whose tests share
a module fixture is one group, ``XDIST_GROUP``, so the fixture is built once). Tests are handed out in collection
order, so the longest (measured: each takes minutes) go first and the many short ones fill the gaps at the end; the
two calibrations come first, on two workers, so that notebook 02, later, reads the load cells' run instead of
waiting for it.
"""

import os
import shutil
import tempfile

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")
# Processes fill the cores (test workers, sweep pools, kernels): a linear-algebra thread pool in each would only
# oversubscribe them.
for _threads in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_threads, "1")

_MADE_HERE = "BASESENSE_SUITE_TMP" not in os.environ
if _MADE_HERE:
    os.environ["BASESENSE_SUITE_TMP"] = tempfile.mkdtemp(prefix="basesense-tests-")
os.environ["TMPDIR"] = os.environ["BASESENSE_SUITE_TMP"]
tempfile.tempdir = None  # read TMPDIR again

#: Modules by their measured time on this 2-core machine, the longest first (the rest keep their order after them).
HEAVY_FIRST = (
    "test_calibration.py",
    "test_tracking.py",
    "test_stiff_contact_stability.py",
    "test_cluster.py",
    "test_static_base_wrench.py",
    "test_notebooks.py",
    "test_insertion.py",
    "test_tool_change.py",
    "test_sweep.py",
    "test_insertion_tilt.py",
    "test_compliance_identification.py",
)
#: Modules whose tests share a module-scoped fixture: each runs on one worker.
XDIST_GROUP = ("test_tracking.py", "test_icub_arm.py", "test_friction_and_drive.py", "test_packaging.py")


@pytest.fixture(autouse=True)
def every_saved_figure_meets_the_standard(monkeypatch):
    """Every figure a test's process writes (a command's PNGs, a Plot function's) is checked against the figure
    standard (``FigureProblems``: a title, labels with units, a legend entry for every line, axes set by the
    data); the test fails naming the file and the fault."""
    from matplotlib.figure import Figure

    from basesense.diagrams.analysis.plots import FigureProblems

    faults, save = [], Figure.savefig

    def checked(fig, path, *args, **kwargs):
        faults.extend(f"{path}: {problem}" for problem in FigureProblems(fig))
        return save(fig, path, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", checked)
    yield
    assert not faults, "figures below the standard:\n" + "\n".join(faults)


def pytest_collection_modifyitems(config, items):
    rank = {name: k for k, name in enumerate(HEAVY_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(HEAVY_FIRST)))
    for item in items:
        if item.path.name in XDIST_GROUP:
            item.add_marker(pytest.mark.xdist_group(item.path.stem))


def pytest_unconfigure(config):
    if _MADE_HERE:
        shutil.rmtree(os.environ["BASESENSE_SUITE_TMP"], ignore_errors=True)

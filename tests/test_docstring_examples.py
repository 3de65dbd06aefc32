"""The ``>>>`` examples in the package's docstrings run (slow ones are marked ``+SKIP`` in place).

Each module is imported by its installed name (``basesense.…``), so an example sees the package as a
user does; ``pytest --doctest-modules`` would import the source folders a second time under their bare
names.
"""

import doctest
import importlib
import os
import pkgutil

import pytest

import basesense.diagrams
import basesense.plants
import basesense.systems

SKIP = {"basesense.diagrams.__main__"}  # importing it runs the command line


def _modules() -> list[str]:
    names = []
    for package in (basesense.plants, basesense.systems, basesense.diagrams):
        names.append(package.__name__)
        names += [m.name for m in pkgutil.walk_packages(package.__path__, package.__name__ + ".")]
    return sorted(n for n in names if n not in SKIP)


MODULES = _modules()


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples_run(name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # examples that write files write them here
    os.environ.setdefault("MPLBACKEND", "Agg")
    module = importlib.import_module(name)
    finder = doctest.DocTestFinder(exclude_empty=True)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    for test in finder.find(module, name):
        runner.run(test)
    result = runner.summarize(verbose=False)
    assert result.failed == 0, f"{name}: {result.failed} of {result.attempted} docstring examples failed"


def test_every_module_shows_its_use_and_every_package_says_what_it_holds():
    """Every module's docstring has a runnable example (Drake's idiom for public builders and systems);
    every package's docstring says what the folder holds (the layers a reader sees in the tree)."""
    missing, silent = [], []
    for name in MODULES:
        module = importlib.import_module(name)
        if module.__file__.endswith("__init__.py"):
            if not (module.__doc__ and len(module.__doc__.strip()) > 40):
                silent.append(name)
        elif not (module.__doc__ and ">>>" in module.__doc__):
            missing.append(name)
    assert not missing, f"modules without a docstring example: {missing}"
    assert not silent, f"packages without a docstring: {silent}"

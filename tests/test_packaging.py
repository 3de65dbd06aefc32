"""The project as a user installs it: a built wheel, in a fresh venv, used from a folder of its own.

The wheel is built from this checkout (pip's isolated build, as ``make`` installs: setuptools and wheel
from the package index or pip's cache) and installed without dependencies into a new venv, which
borrows this venv's packages (drake, numpy, ...) through a path entry; the editable install's import
hook is not active there, so only the wheel provides ``basesense``.
"""

import json
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("packaging")
    # Build from a copy of the sources (setuptools writes build/ and *.egg-info next to them).
    source = tmp / "source"
    shutil.copytree(
        ROOT,
        source,
        ignore=shutil.ignore_patterns(
            ".venv", ".git", "out", "build", "*.egg-info", "__pycache__", ".pytest_cache", ".ruff_cache"
        ),
    )
    wheels = tmp / "wheels"
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(wheels), str(source)], check=True, cwd=tmp
    )
    wheel = next(wheels.glob("basesense-*.whl"))
    venv = tmp / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    python = venv / "bin" / "python"
    subprocess.run([str(python), "-m", "pip", "install", "-q", "--no-deps", "--no-index", str(wheel)], check=True)
    site = subprocess.run(
        [str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout.strip()
    # The dependencies from this venv: a plain path entry (its .pth files, the editable hook among them, are
    # not processed from there).
    (Path(site) / "borrowed_dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    work = tmp / "elsewhere"
    work.mkdir()
    return {"wheel": wheel, "python": python, "bin": venv / "bin", "site": Path(site), "cwd": work}


def _run(installed, *args, check=True):
    return subprocess.run([*args], cwd=installed["cwd"], capture_output=True, text=True, check=check, timeout=600)


def test_the_wheel_installs_one_top_level_name(installed):
    names = zipfile.ZipFile(installed["wheel"]).namelist()
    tops = {n.split("/")[0] for n in names if not n.split("/")[0].endswith((".dist-info", ".data"))}
    assert tops == {"basesense"}, tops
    for data in (
        "basesense/plants/models/tx90l.urdf",
        "basesense/plants/models/puma560.urdf",
        "basesense/plants/config/tx90l_friction.yaml",
        "basesense/plants/config/puma560_friction.yaml",
    ):
        assert data in names, data
    for name in ("plants", "systems", "diagrams", "tools"):
        assert not (installed["site"] / name).exists(), name


def test_installed_package_imports_and_reads_its_data(installed):
    code = (
        "import basesense.plants.station, basesense.diagrams.analysis\n"
        "from importlib import resources\n"
        "from basesense.plants.friction import LoadFrictionConfig\n"
        "urdf = resources.files('basesense.plants.models').joinpath('tx90l.urdf').read_text()\n"
        "assert '<robot name=\"tx90l\"' in urdf\n"
        "print(basesense.plants.station.__file__)\n"
        "print(len(LoadFrictionConfig('puma560').breakaway_pos))\n"
    )
    out = _run(installed, str(installed["python"]), "-c", code).stdout.split()
    assert out[0].startswith(str(installed["site"])), out  # the wheel's copy, not the source tree
    assert out[1] == "6"


def test_the_generic_names_are_not_ours(installed):
    for name in ("diagrams", "plants", "systems", "tools"):
        r = _run(installed, str(installed["python"]), "-c", f"import {name}", check=False)
        assert r.returncode != 0 and "ModuleNotFoundError" in r.stderr, name


def test_console_script_lists_and_runs_a_scenario(installed):
    basesense = str(installed["bin"] / "basesense")
    listed = _run(installed, basesense, "scenarios").stdout.splitlines()
    assert len(listed) >= 11, listed
    config = installed["cwd"] / "single_joint.yaml"
    config.write_text("duration: 0.2\nkd: 4.0\n")
    _run(installed, basesense, "run", "single_joint", "--config", str(config), "--out", "out/run")
    metrics = json.loads((installed["cwd"] / "out" / "run" / "metrics.json").read_text())
    assert abs(metrics["final_error_rad"]) < 0.1, metrics

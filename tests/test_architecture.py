"""The package's layers, read from its source: imports point one way and nothing hides a cycle.

cli/report -> studies -> scenarios -> analysis -> systems -> plants (the README's layout: one name,
layers a reader sees in the tree). Checked on the AST of every module, so a new file is covered
without listing it.
"""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: Folder (relative to the repository) -> installed package name.
PACKAGES = {"plants": "basesense.plants", "systems": "basesense.systems", "diagrams": "basesense.diagrams"}
#: Layer of a module, by the longest matching prefix; a module may import its own layer or lower ones.
LAYERS = {
    "basesense.plants": 0,
    "basesense.systems": 1,
    "basesense.diagrams.analysis": 2,
    "basesense.diagrams.scenarios": 3,
    "basesense.diagrams.studies": 4,
    "basesense.diagrams": 5,  # cli, report, __main__
}


def _modules() -> dict[str, Path]:
    out = {}
    for folder, package in PACKAGES.items():
        for path in (ROOT / folder).rglob("*.py"):
            parts = path.relative_to(ROOT / folder).with_suffix("").parts
            name = ".".join((package, *parts))
            out[name.removesuffix(".__init__")] = path
    return out


def _layer(module: str) -> int:
    best = max((p for p in LAYERS if module == p or module.startswith(p + ".")), key=len)
    return LAYERS[best]


def _imports(path: Path) -> list[tuple[str, bool, int]]:
    """(imported module, at module level, line) for every basesense import of the file."""
    tree = ast.parse(path.read_text())
    top = {id(n) for n in tree.body}
    out = []
    for node in ast.walk(tree):
        names = []
        if isinstance(node, ast.ImportFrom) and node.module:
            names = [node.module]
        elif isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        for n in names:
            if n.split(".")[0] in ("basesense", "plants", "systems", "diagrams", "tools"):
                out.append((n, id(node) in top, node.lineno))
    return out


MODULES = _modules()


def test_every_import_uses_the_installed_name():
    bad = [
        f"{p.relative_to(ROOT)}:{line} imports {m}"
        for p in MODULES.values()
        for m, _, line in _imports(p)
        if not m.startswith("basesense.")
    ]
    assert not bad, bad


def test_layers_import_only_downward():
    bad = []
    for name, path in MODULES.items():
        for m, _, line in _imports(path):
            if m in MODULES and _layer(m) > _layer(name):
                bad.append(
                    f"{path.relative_to(ROOT)}:{line} ({name}, layer {_layer(name)}) imports {m} (layer {_layer(m)})"
                )
    assert not bad, "\n".join(bad)


def test_no_function_local_import_of_the_package():
    """Local imports dodge cycles; lazy imports of optional dependencies (control, dask) are not ours."""
    bad = [
        f"{p.relative_to(ROOT)}:{line} imports {m} inside a function"
        for p in MODULES.values()
        for m, top, line in _imports(p)
        if not top
    ]
    assert not bad, bad


def test_no_import_cycle():
    graph = {name: {m for m, _, _ in _imports(path) if m in MODULES and m != name} for name, path in MODULES.items()}
    state: dict[str, int] = {}

    def visit(node, stack):
        state[node] = 1
        for nxt in graph[node]:
            if state.get(nxt) == 1:
                pytest.fail("import cycle: " + " -> ".join([*stack[stack.index(nxt) :], nxt]))
            if nxt not in state:
                visit(nxt, [*stack, nxt])
        state[node] = 2

    for name in graph:
        if name not in state:
            visit(name, [name])


def test_the_tree_holds_the_layers():
    for folder in ("diagrams/analysis", "diagrams/scenarios", "diagrams/studies"):
        assert (ROOT / folder / "__init__.py").is_file(), folder
    assert not (ROOT / "tools").exists(), "tools/ would install a top-level 'tools' package"


#: The plug-in layer: the only modules that may compare a mount, wrench-source or arm kind's name (CONVENTIONS.md,
#: "Plug-ins"): the registries, each mount's own module and its sensor chain, the profile loader.
PLUGIN_LAYER = {
    "basesense.plants.mounts",
    "basesense.plants.arm_profile",
    "basesense.systems.base_sensors",
    "basesense.systems.base_sensor_chain",
    *(m for m in MODULES if m.startswith("basesense.plants.mount_")),
    *(m for m in MODULES if m.endswith("_sensor") and m.startswith("basesense.systems.")),
}
#: The study of one paper's robot (the BSC paper's Titan II, whose hydraulics are modelled for it alone).
PAPER_ROBOT_STUDIES = {"basesense.diagrams.scenarios.titan2_tracking"}
#: Gattringer's identification of its two reduced sensors (eqs. 8/14/17): its regressors and results are per
#: sensor by nature, named by the calibration's format, not dispatched on a mount (the study about that paper).
IDENTIFICATION = {
    "basesense.systems.calibration",
    "basesense.systems.base_wrench_reconstruction",
    "basesense.diagrams.studies.calibration_run",
    "basesense.diagrams.studies.paper_chain",
}


def _kind_names() -> set[str]:
    from basesense.plants.arm_profile import BUILTIN_ARMS
    from basesense.plants.mounts import MOUNTS
    from basesense.systems.base_sensors import SOURCES

    return set(MOUNTS) | set(SOURCES) | set(BUILTIN_ARMS)


def _kind_comparisons(path: Path, kinds: set[str]) -> list[str]:
    """`x == "load_cells"`, `x != "tx90l"`, `x in ("six_axis", ...)` and check_choice(..., (kinds...)) in a file."""
    found = []

    def constants(node) -> set:
        if isinstance(node, ast.Constant) and isinstance(node.value, str):
            return {node.value}
        if isinstance(node, ast.Tuple | ast.List | ast.Set):
            return {e.value for e in node.elts if isinstance(e, ast.Constant) and isinstance(e.value, str)}
        return set()

    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Compare):
            for side in [node.left, *node.comparators]:
                if constants(side) & kinds:
                    found.append(f"{path.name}:{node.lineno}")
        elif isinstance(node, ast.Call) and getattr(node.func, "id", None) == "check_choice" and len(node.args) > 2:
            if constants(node.args[2]) & kinds and constants(node.args[0]) != {"chain"}:  # a chain "ideal" is no mount
                found.append(f"{path.name}:{node.lineno}")
    return found


def test_no_module_outside_the_plugin_layer_compares_a_kind_name():
    kinds = _kind_names()
    allowed = PLUGIN_LAYER | IDENTIFICATION | PAPER_ROBOT_STUDIES
    offenders = [hit for name, path in MODULES.items() if name not in allowed for hit in _kind_comparisons(path, kinds)]
    assert not offenders, f"kind names compared outside the plug-in layer: {offenders}"


def test_the_kind_scan_sees_a_comparison():
    # The scan above is no test unless it finds one where there is one.
    import tempfile

    with tempfile.NamedTemporaryFile("w", suffix=".py", delete=False) as f:
        f.write('if station.mount == "load_cells" or arm in ("tx90l", "x"):\n    pass\n')
    assert len(_kind_comparisons(Path(f.name), _kind_names())) == 2

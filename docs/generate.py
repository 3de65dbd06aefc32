"""Writes the documentation pages that are read off the code, so that they cannot lag it (`make docs` runs this,
then `mkdocs build --strict`).

- ``docs/generated/commands.md``: every subcommand's ``--help``, as the parser prints it;
- ``docs/generated/registry.md``: every registered scenario and study, its config's fields with their defaults;
- ``docs/generated/pipeline.md``: the base-sensor pipeline drawn as the diagram ``AddBaseSensorWrenchEstimate``
  builds (a Mermaid graph of its systems and the connections between them, read from the built diagram);
- ``docs/api/*.md``: one page a module of ``plants``, ``systems`` and ``diagrams`` (mkdocstrings renders the
  docstrings), and ``docs/api/index.md`` listing them;
- ``build/docs_src/basesense``: the package as its import name, for mkdocstrings' static reading;
- ``docs/notebooks/*.ipynb`` (with ``--notebooks``): every notebook executed in its short mode
  (``BASESENSE_SHORT=1``, as the tests run them, from the repository's root), outputs kept, for mkdocs-jupyter;
  and ``docs/generated/figures``: ``basesense demo --short``'s plots, which the study pages show.

Run from the repository's root: ``python docs/generate.py [--notebooks]``.
"""

import argparse
import contextlib
import dataclasses
import io
import os
import pkgutil
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
GENERATED = DOCS / "generated"
API = DOCS / "api"
LAYERS = ("plants", "systems", "diagrams")


def _package_tree() -> None:
    """``build/docs_src/basesense/{plants,systems,diagrams}`` as links to the source folders."""
    tree = ROOT / "build" / "docs_src" / "basesense"
    shutil.rmtree(tree.parent, ignore_errors=True)
    tree.mkdir(parents=True)
    for layer in LAYERS:
        (tree / layer).symlink_to(ROOT / layer, target_is_directory=True)


def _commands() -> str:
    from basesense.diagrams import cli

    parser = cli._parser()
    lines = [
        "# Command reference",
        "",
        "Each subcommand's `--help`, printed by the parser this page was built from (`docs/generate.py`).",
        "",
        "```text",
        parser.format_help().rstrip(),
        "```",
        "",
    ]
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    for name, command in sub.choices.items():
        lines += [f"## `basesense {name}`", "", "```text", command.format_help().rstrip(), "```", ""]
    return "\n".join(lines)


def _field_rows(config) -> list[str]:
    rows = []
    for f in dataclasses.fields(config):
        value = getattr(config, f.name)
        if dataclasses.is_dataclass(value):
            shown = f"*{type(value).__name__}* (nested)"
        else:
            shown = f"`{value!r}`" if len(repr(value)) <= 60 else f"`{repr(value)[:57]}...`"
        rows.append(f"| `{f.name}` | {shown} |")
    return rows


def _registry() -> str:
    from basesense.diagrams.analysis.registry import GetScenario, ScenarioNames

    specs = [GetScenario(name) for name in ScenarioNames()]
    lines = [
        "# Scenarios and studies",
        "",
        "Every name `basesense run NAME`, `basesense sweep NAME` and (scenarios) `basesense linearize NAME` reach, "
        "read off the registry (`basesense.diagrams.analysis.registry`). A config's fields are documented, with "
        "their units, in its dataclass (follow the link); the table gives each field's default.",
        "",
    ]
    for group, is_study in (("Scenarios", False), ("Studies", True)):
        lines += [f"## {group}", ""]
        for spec in specs:
            if spec.study != is_study:
                continue
            config_type = spec.config_type
            module = config_type.__module__
            page = f"../api/{module.split('.', 1)[1]}.md#{module}.{config_type.__name__}"
            lines += [
                f"### `{spec.name}`",
                "",
                spec.description[0].upper() + spec.description[1:] + ".",
                "",
                f"Config: [`{config_type.__name__}`]({page})"
                + (f"; exported ports' units: {', '.join(f'`{p}`' for p in spec.units)}" if spec.units else "")
                + (f"; scalar metrics: {', '.join(f'`{m}`' for m in spec.metrics)}" if spec.metrics else ""),
                "",
                "| field | default |",
                "|---|---|",
                *_field_rows(config_type()),
                "",
            ]
    return "\n".join(lines)


def _mermaid_id(name: str) -> str:
    return "".join(c if c.isalnum() else "_" for c in name) or "root"


def _pipeline() -> str:
    from pydrake.systems.framework import DiagramBuilder

    from basesense.plants.station import MakeStation, StationConfig
    from basesense.systems.arm_model import ArmModel
    from basesense.systems.base_sensor_wrench_estimate import (
        AddBaseSensorWrenchEstimate,
        BaseSensorWrenchEstimateConfig,
    )

    station = MakeStation(StationConfig(arm="tx90l", mount="load_cells"))
    builder = DiagramBuilder()
    sd = builder.AddNamedSystem("station", station.diagram)
    AddBaseSensorWrenchEstimate(
        builder, sd, station, model=ArmModel("tx90l"), config=BaseSensorWrenchEstimateConfig(source="load_cells")
    )
    diagram = builder.Build()
    edges = []
    for (dst, dst_port), (src, src_port) in diagram.connection_map().items():
        label = src.get_output_port(src_port).get_name()
        into = dst.get_input_port(dst_port).get_name()
        label = label if label == into else f"{label} → {into}"
        edges.append(f'    {_mermaid_id(src.get_name())} -- "{label}" --> {_mermaid_id(dst.get_name())}')
    names = sorted({s.get_name() for s in diagram.GetSystems()})
    nodes = [f'    {_mermaid_id(n)}["{n}"]' for n in names]
    return "\n".join(
        [
            "```mermaid",
            "flowchart LR",
            *nodes,
            *sorted(edges),
            "```",
        ]
    )


def _api_pages() -> list[str]:
    shutil.rmtree(API, ignore_errors=True)
    API.mkdir(parents=True)
    modules = []
    for layer in LAYERS:
        package = __import__(f"basesense.{layer}", fromlist=["_"])
        for info in pkgutil.walk_packages(package.__path__, f"basesense.{layer}."):
            if info.name.rsplit(".", 1)[-1].startswith("_") or info.name.endswith(".models"):
                continue
            modules.append(info.name)
    index = ["# API reference", "", "One page a module, rendered from its docstrings.", ""]
    for layer in LAYERS:
        index += [f"## `basesense.{layer}`", ""]
        for name in sorted(m for m in modules if m.startswith(f"basesense.{layer}.")):
            page = API / f"{name.split('.', 1)[1]}.md"
            page.write_text(f"# `{name}`\n\n::: {name}\n")
            summary = (sys.modules.get(name) or __import__(name, fromlist=["_"])).__doc__ or ""
            first = summary.strip().split("\n\n")[0].replace("\n", " ")
            index.append(f"- [`{name}`]({page.name}): {first}")
        index.append("")
    (API / "index.md").write_text("\n".join(index))
    return modules


def _notebooks() -> list[str]:
    """Executes every notebook (two kernels at a time: this machine's cores) into ``docs/notebooks``."""
    from concurrent.futures import ThreadPoolExecutor

    import nbformat
    from nbclient import NotebookClient

    from basesense.diagrams.analysis.runtime import SHORT_ENV

    os.environ[SHORT_ENV] = "1"
    target = DOCS / "notebooks"
    shutil.rmtree(target, ignore_errors=True)
    target.mkdir()
    paths = sorted((ROOT / "notebooks").glob("*.ipynb"))

    def run(path: Path) -> str:
        nb = nbformat.read(path, as_version=4)
        NotebookClient(nb, timeout=900, kernel_name="python3", resources={"metadata": {"path": str(ROOT)}}).execute()
        nbformat.write(nb, target / path.name)
        return path.name

    with ThreadPoolExecutor(max_workers=2) as pool:
        return list(pool.map(run, paths))


def _start_figures() -> subprocess.Popen:
    """Starts ``basesense demo --short`` into ``docs/generated/figures`` (about a minute, beside the notebooks): the
    study pages show its plots, drawn by the code they document."""
    target = GENERATED / "figures"
    shutil.rmtree(target, ignore_errors=True)
    command = [sys.executable, "-m", "basesense.diagrams", "demo", "--short", "--out", str(target)]
    return subprocess.Popen(command, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--notebooks", action="store_true", help="also execute the notebooks into docs/notebooks")
    args = parser.parse_args()
    os.chdir(ROOT)
    _package_tree()
    GENERATED.mkdir(exist_ok=True)
    with contextlib.redirect_stdout(io.StringIO()):
        (GENERATED / "commands.md").write_text(_commands())
        (GENERATED / "registry.md").write_text(_registry())
        (GENERATED / "pipeline.md").write_text(_pipeline())
    modules = _api_pages()
    print(f"docs/generate.py: {len(modules)} API pages, the command and registry references, the pipeline graph")
    if args.notebooks:
        figures = _start_figures()
        print(f"docs/generate.py: executed {', '.join(_notebooks())}")
        _, err = figures.communicate()
        if figures.returncode != 0:
            raise SystemExit(f"docs/generate.py: basesense demo --short failed:\n{err}")
        print("docs/generate.py: the study pages' plots (basesense demo --short)")


if __name__ == "__main__":
    main()

"""The ``basesense`` command line (also ``python -m diagrams``).

Subcommands (each writes metrics.json and PNG plots to ``--out DIR``):

    basesense static --arm tx90l --mount load_cells --q 0 0.5 0 0 0.6 0 --out out/static
    basesense static --config my.yaml --set station.tool.mass=3.0 --out out/static
    basesense demo --out out          # static job on every mount, report.md with plots

``--config`` takes a YAML file of the scenario's dataclass (unknown keys are refused),
``--set key=value`` overrides one field by its dotted path (the value is read as YAML).
Bad arguments exit with code 2 and one line saying what is wrong.

Example:
    >>> from diagrams.cli import main
    >>> main(["static", "--arm", "nope"])  # doctest: +SKIP
    basesense: error: --arm: 'nope' is not one of puma560, tx90l
"""

import argparse
import dataclasses
import json
import sys
from pathlib import Path

import numpy as np
import yaml
from pydrake.common.yaml import yaml_load_typed

from diagrams.divergence import DivergenceError
from diagrams.report import PlotBaseWrench, WriteDemoReport
from diagrams.static_scenario import RunStatic, StaticScenario
from plants.station import ARMS, MOUNTS
from plants.validation import ConfigError


class UsageError(Exception):
    """A bad command-line argument; printed as one line, exit code 2."""


def _apply_set(obj, assignment: str) -> None:
    if "=" not in assignment:
        raise UsageError(f"--set {assignment}: expected key=value")
    key, text = assignment.split("=", 1)
    target = obj
    parts = key.split(".")
    for part in parts[:-1]:
        if not dataclasses.is_dataclass(target) or not hasattr(target, part):
            raise UsageError(f"--set {key}: no field '{part}'")
        target = getattr(target, part)
    leaf = parts[-1]
    if not dataclasses.is_dataclass(target) or leaf not in {f.name for f in dataclasses.fields(target)}:
        raise UsageError(f"--set {key}: no field '{leaf}'")
    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError:
        raise UsageError(f"--set {key}: cannot read value '{text}'") from None
    old = getattr(target, leaf)
    if isinstance(old, float) and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if isinstance(old, list) and isinstance(value, list):
        value = [float(v) for v in value]
    if old is not None and not isinstance(value, type(old)):
        raise UsageError(f"--set {key}: expected {type(old).__name__}, got '{text}'")
    setattr(target, leaf, value)


def _load_scenario(args) -> StaticScenario:
    if args.config:
        path = Path(args.config)
        if not path.is_file():
            raise UsageError(f"--config {args.config}: no such file")
        try:
            scenario = yaml_load_typed(schema=StaticScenario, filename=str(path))
        except Exception as e:
            raise UsageError(f"--config {args.config}: {str(e).splitlines()[0]}") from None
    else:
        scenario = StaticScenario()
    if args.arm:
        if args.arm not in ARMS:
            raise UsageError(f"--arm: '{args.arm}' is not one of {', '.join(ARMS)}")
        scenario.station.arm = args.arm
    if args.mount:
        if args.mount not in MOUNTS:
            raise UsageError(f"--mount: '{args.mount}' is not one of {', '.join(MOUNTS)}")
        scenario.station.mount = args.mount
    if args.q is not None:
        scenario.station.q0 = [float(x) for x in args.q]
    if args.q_deg is not None:
        scenario.station.q0 = [float(np.radians(x)) for x in args.q_deg]
    if args.settle_time is not None:
        scenario.settle_time = args.settle_time
    for assignment in args.set or []:
        _apply_set(scenario, assignment)
    try:
        scenario.validate()
    except ConfigError as e:
        raise UsageError(str(e)) from None
    return scenario


def _run_static(args) -> int:
    scenario = _load_scenario(args)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    metrics, logs = RunStatic(scenario)
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2))
    PlotBaseWrench(logs, metrics, out / "base_wrench.png")
    print(f"static {metrics['arm']} on {metrics['mount']}: base wrench relative error "
          f"{metrics['base_wrench_relative_error']:.2e}, lowest mount mode "
          f"{metrics.get('mount_lowest_natural_frequency_hz', float('nan')):.1f} Hz -> {out}")  # fmt: skip
    return 0


def _run_demo(args) -> int:
    WriteDemoReport(Path(args.out), short=args.short)
    return 0


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="basesense", description="Base-sensed force control in pydrake.")
    sub = parser.add_subparsers(dest="command", required=True)
    st = sub.add_parser("static", help="settle at a pose; compare the base wrench with an independent computation")
    st.add_argument("--arm")
    st.add_argument("--mount")
    st.add_argument("--q", nargs=6, type=float, metavar="RAD", help="joint angles [rad]")
    st.add_argument("--q-deg", nargs=6, type=float, metavar="DEG", help="joint angles [deg]")
    st.add_argument("--settle-time", type=float, help="simulated time before the readout [s]")
    st.add_argument("--config", help="YAML file of the StaticScenario dataclass")
    st.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a field (dotted path)")
    st.add_argument("--out", required=True)
    st.set_defaults(func=_run_static)
    demo = sub.add_parser("demo", help="static job on every mount with both arms; out/report.md")
    demo.add_argument("--out", default="out")
    demo.add_argument("--short", action="store_true", help="short horizons (tests)")
    demo.set_defaults(func=_run_demo)
    return parser


def main(argv=None) -> int:
    """Entry point; returns the exit code (2 for bad arguments, 1 for a diverged run)."""
    parser = _parser()

    def _error(message):
        print(f"basesense: error: {message}", file=sys.stderr)
        raise SystemExit(2)

    parser.error = _error
    for action in parser._subparsers._group_actions[0].choices.values():
        action.error = _error
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except UsageError as e:
        print(f"basesense: error: {e}", file=sys.stderr)
        return 2
    except DivergenceError as e:
        print(f"basesense: {e}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())

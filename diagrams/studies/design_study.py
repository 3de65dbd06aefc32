"""``basesense design``: a base sensor's layout chosen by simulation, over a grid or a random sample of a family's
geometry (the optimization Gattringer et al. 2021 §8 leave to future work).

For an arm and a mount family, every design (a point of ``grid`` or ``random``) is scored by the ``mount_design``
scenario (``diagrams/studies/mount_design.py``) on the sweep engine, local or Dask, beside the paper's references:
its 8 mm four-spoke plate, the 10 mm alternative its FE runs weighed, and its three load cells. The study writes

- ``results.csv``: a row a design (its name, the design fields set, every figure), units in the header;
- ``pareto.png``: the estimate's noise floor against the lowest base mode and against the TCP's sag at reach,
  the fronts drawn, the references marked;
- ``report.md``: the designs on either front and what each gains and costs against the paper's 8 mm plate;
- ``designs/`` and ``references_<family>/``: the sweeps' own records (``--resume`` continues them).

The design fields of each family (``DESIGN_FIELDS``): a name and the config fields it sets (a cell's rating sets
the mount's rating and its bridges' full scale together). A field of another family, a value the family's
``validate()`` refuses (a non-positive thickness, a gauge off its spoke) or a plate larger than the footprint is
refused before anything runs, naming ``grid.<field>``.

Examples:
    >>> from basesense.diagrams.studies.design_study import DesignStudyConfig
    >>> config = DesignStudyConfig(grid={"thickness": [0.006, 0.008]})
    >>> config.validate()
    >>> [p["thickness"] for p in config.designs()]
    [0.006, 0.008]
"""

import copy
import csv
import functools
import itertools
import math
from dataclasses import dataclass, field
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from basesense.diagrams.analysis.configs import DumpConfig
from basesense.diagrams.analysis.json_output import StrictJson
from basesense.diagrams.analysis.plots import SaveFigure
from basesense.diagrams.analysis.registry import StudySpec
from basesense.diagrams.analysis.sweep import (
    MAX_SWEEP_POINTS,
    ClaimStudyFolder,
    RunConcurrently,
    RunSweep,
    StudyExecutor,
    SweepExecution,
    SweepSpec,
)
from basesense.diagrams.studies.mount_design import FIGURES, MountDesignConfig
from basesense.plants.mount_force_plate import ForcePlateMountConfig
from basesense.plants.mount_load_cells import LoadCellMountConfig
from basesense.plants.mount_spoke_plate import SpokePlateMountConfig
from basesense.plants.mounts import MountName
from basesense.plants.validation import ConfigError, check_scalar, field_prefix, show
from basesense.systems.base_sensors import SensorFor

#: Each family's design fields: name -> the config fields (of ``MountDesignConfig``) it sets.
DESIGN_FIELDS = {
    SpokePlateMountConfig: {
        **{f: (f"mount.{f}",) for f in ("thickness", "hub_radius", "spoke_length", "spoke_width", "gauge_distance")},
        "gauge_factor": ("sensor.bridges.gauge_factor",),
        "supply_voltage": ("sensor.bridges.supply_voltage",),
        "noise_density": ("sensor.bridges.channel.noise_density",),
    },
    LoadCellMountConfig: {
        **{f: (f"mount.{f}",) for f in ("b_B", "l_B1", "l_B2", "cell_depth", "vertical_stiffness")},
        "transverse_stiffness": ("mount.transverse_stiffness",),
        "rated_force": ("mount.rated_force", "sensor.bridges.rated_force"),
        "sensitivity": ("sensor.bridges.sensitivity",),
        "supply_voltage": ("sensor.bridges.supply_voltage",),
        "noise_density": ("sensor.bridges.channel.noise_density",),
    },
    ForcePlateMountConfig: {
        f: (f"mount.{f}",) for f in ("a", "b", "sensor_depth", "sensor_axial_stiffness", "sensor_shear_stiffness")
    },
}
#: The design fields' units (the header of ``results.csv``).
FIELD_UNITS = {
    **dict.fromkeys(("thickness", "hub_radius", "spoke_length", "spoke_width", "gauge_distance"), "m"),
    **dict.fromkeys(("b_B", "l_B1", "l_B2", "cell_depth", "a", "b", "sensor_depth"), "m"),
    **dict.fromkeys(("vertical_stiffness", "transverse_stiffness", "sensor_axial_stiffness"), "N/m"),
    "sensor_shear_stiffness": "N/m",
    "gauge_factor": "-",
    "supply_voltage": "V",
    "noise_density": "V/√Hz",
    "rated_force": "N",
    "sensitivity": "V/V",
}
#: Each family's grid when none is given: the plate's thickness from 6 to 12 mm (the paper weighed 8 and 10 mm), the
#: cells' rating from 150 to 600 kg (their bridges' full scale with it; their stiffness is a field of its own), the
#: force plate's sensor spacing.
DEFAULT_GRIDS = {
    SpokePlateMountConfig: {"thickness": [round(0.006 + 0.001 * i, 3) for i in range(7)]},
    LoadCellMountConfig: {"rated_force": [float(kg * 9.80665) for kg in (150, 225, 300, 450, 600)]},
    ForcePlateMountConfig: {"a": [0.08, 0.10, 0.12, 0.14, 0.16]},
}
#: The paper's designs the study scores beside the grid: name -> (family, design fields set).
REFERENCES = {
    "paper 8 mm plate": (SpokePlateMountConfig, {"thickness": 0.008}),
    "10 mm plate": (SpokePlateMountConfig, {"thickness": 0.010}),
    "paper load cells": (LoadCellMountConfig, {}),
}
#: The two trade-offs drawn and reported: (x figure, maximize x?) against the noise floor (minimized).
TRADE_OFFS = (("lowest_mode_hz", True), ("tcp_sag_stretched_mm", False))
FLOOR = "ee_force_floor_N"


def _family_fields(mount) -> dict:
    return DESIGN_FIELDS.get(type(mount), {})


def _design_default(design: MountDesignConfig, family: type) -> MountDesignConfig:
    """``design`` with the family's default mount and sensor (the scoring settings kept)."""
    out = copy.deepcopy(design)
    out.mount = family()
    out.sensor = SensorFor(out.mount).source_type()
    return out


@dataclass
class DesignStudyConfig:
    """A design study.

    Attributes:
        design: The scored design's arm, its family's defaults (``mount`` and ``sensor``: every field not swept
            keeps its value here) and the scoring (``MountDesignConfig``).
        grid: Design field -> values: the designs are the cartesian product (first field slowest); None: the
            family's ``DEFAULT_GRIDS`` (unless ``random`` is given).
        random: Design field -> [low, high]: ``samples`` designs drawn uniformly (instead of a grid).
        samples: Number of random designs.
        seed: Seeds the random draw and the sensors' noise (every design the same noise: common random numbers).
        references: Score the paper's designs beside them (``REFERENCES``).
        execution: Where the designs run (the sweep engine's local pool or a Dask cluster).
    """

    design: MountDesignConfig = field(default_factory=MountDesignConfig)
    grid: dict[str, list[float]] | None = None
    random: dict[str, list[float]] = field(default_factory=dict)
    samples: int = 0
    seed: int = 0
    references: bool = True
    execution: SweepExecution = field(default_factory=SweepExecution)

    def validate(self) -> None:
        """Raises ConfigError naming the first bad field (every design is checked: nothing runs on a bad one)."""
        with field_prefix("design."):
            self.design.validate()
        with field_prefix("execution."):
            self.execution.validate()
        if self.grid is not None and self.random:
            raise ConfigError("grid: give a grid or a random sample (random with samples), not both")
        if self.grid is not None and not self.grid:
            raise ConfigError("grid: empty (None: the family's default grid)")
        check_scalar("seed", self.seed, nonnegative=True)
        fields = _family_fields(self.design.mount)
        family = MountName(self.design.mount)
        if not fields:
            raise ConfigError(f"design.mount: the {family} mount has no design fields here")
        which = "random" if self.random else "grid"
        for name, values in (self.random or self.designs_grid()).items():
            if name not in fields:
                owners = [t.KIND for t, f in DESIGN_FIELDS.items() if name in f]
                where = f"a design field of {', '.join(owners)}, not of {family}" if owners else "not a design field"
                raise ConfigError(f"{which}.{name}: {where} ({family}'s: {', '.join(fields)})", field=f"{which}.{name}")
            if not isinstance(values, list) or not values:
                raise ConfigError(f"{which}.{name}: needs a non-empty list of values")
            for v in values:
                check_scalar(f"{which}.{name}", v)
            if which == "random" and (len(values) != 2 or not values[0] < values[1]):
                raise ConfigError(f"random.{name}: needs [low, high] with low < high, got {values}")
        if self.samples and not self.random:
            raise ConfigError(f"samples: {self.samples!r} random designs need random (FIELD: [LOW, HIGH])")
        if self.random and (isinstance(self.samples, bool) or not isinstance(self.samples, int) or self.samples < 1):
            raise ConfigError(f"samples: {self.samples!r} must be a positive integer with random")
        count = self.samples if self.random else math.prod(map(len, self.designs_grid().values()))
        if count > MAX_SWEEP_POINTS:
            raise ConfigError(f"{which}: {count:,} designs; a study takes at most {MAX_SWEEP_POINTS:,}")
        for values in self.designs():
            self.design_config(values)

    def designs_grid(self) -> dict:
        """The grid the designs come from: ``grid``, or the family's default (``DEFAULT_GRIDS``); {} with ``random``."""
        if self.random:
            return {}
        return self.grid if self.grid is not None else DEFAULT_GRIDS.get(type(self.design.mount), {})

    def designs(self) -> list[dict]:
        """Every design as {design field: value}, in order."""
        if not self.random:
            grid = self.designs_grid()
            keys = list(grid)
            combos = itertools.product(*([_tidy(v) for v in values] for values in grid.values()))
            return [dict(zip(keys, combo, strict=True)) for combo in combos]
        rng = np.random.default_rng(self.seed)
        keys = list(self.random)
        lows, highs = (np.array([self.random[k][i] for k in keys], float) for i in (0, 1))
        return [
            dict(zip(keys, map(float, row), strict=True)) for row in rng.uniform(lows, highs, (self.samples, len(keys)))
        ]

    def design_config(self, values: dict, base: MountDesignConfig | None = None) -> MountDesignConfig:
        """The scored design for ``values`` ({design field: value}) on ``base`` (default: ``design``), validated.

        Raises:
            ConfigError: naming ``grid.<field>`` (or ``random.<field>``) and the design.
        """
        config = copy.deepcopy(base if base is not None else self.design)
        fields = _family_fields(config.mount)
        for name, value in values.items():
            for path in fields[name]:
                *parents, leaf = path.split(".")
                target = config
                for part in parents:
                    target = getattr(target, part)
                setattr(target, leaf, float(value))
        try:
            config.validate()
        except ConfigError as e:
            named = next((n for n in values for p in fields[n] if str(e).startswith(p)), next(iter(values), ""))
            which = "random" if self.random else "grid"
            shown = ", ".join(f"{n}={show(v)}" for n, v in values.items())
            raise ConfigError(f"{which}.{named}: the design {shown}: {e}", field=f"{which}.{named}") from None
        return config


def _tidy(value) -> float:
    """A grid value to 12 significant digits (``0.006:0.012:7`` gives 0.009000000000000001 from linspace)."""
    return float(f"{float(value):.12g}")


def _cases(designs: dict, fields: dict) -> list[dict]:
    """Sweep cases (config path -> value) of named designs ({name: {design field: value}}), every case the same
    paths (a field that sets two config fields sets both)."""
    return [{path: value for n, value in values.items() for path in fields[n]} for values in designs.values()]


def RunDesignStudy(config: DesignStudyConfig, out, *, progress: bool = True, resume: bool = False) -> dict:
    """Scores every design and the references, writes ``results.csv``, ``pareto.png`` and ``report.md`` into
    ``out``; returns {"rows": one dict a design (``name``, ``reference``, the design fields, the figures,
    ``status``), "fronts": {trade-off: the front's names}}.

    Raises:
        ConfigError: a bad config or ``out`` (before anything runs).
    """
    config.validate()
    out = Path(out)
    ClaimStudyFolder(out, "base_sensor_design", resume, write=False)
    family = type(config.design.mount)
    fields = _family_fields(config.design.mount)
    named = {f"design {i + 1}": values for i, values in enumerate(config.designs())}
    # Each sweep: (folder, its base config, {name: design fields}); the references on their family's defaults.
    sweeps = [("designs", config.design, named)]
    if config.references:
        for ref_family in dict.fromkeys(f for f, _ in REFERENCES.values()):
            members = {n: v for n, (f, v) in REFERENCES.items() if f is ref_family}
            sweeps.append((f"references_{ref_family.KIND}", _design_default(config.design, ref_family), members))
    jobs = {}
    with StudyExecutor(config.execution) as executor:
        ClaimStudyFolder(out, "base_sensor_design", resume)
        for folder, base, members in sweeps:
            fam_fields = DESIGN_FIELDS[type(base.mount)]
            keys = {n for v in members.values() for n in v}
            padded = {
                n: {k: v.get(k, _value(base, fam_fields[k][0])) for k in sorted(keys)} for n, v in members.items()
            }
            cases = _cases(padded, fam_fields) if keys else [{"arm": base.arm}] * len(members)
            spec = SweepSpec(
                scenario="mount_design", cases=cases, base=DumpConfig(base), seed=config.seed, common_seed=True
            )
            jobs[folder] = functools.partial(
                RunSweep,
                spec,
                out / folder,
                executor=executor,
                workers=config.execution.workers,
                progress=progress,
                resume=resume and (out / folder / "sweep.json").exists(),
            )
        found = RunConcurrently(jobs, executor)
    rows = []
    for folder, base, members in sweeps:
        own = type(base.mount) is family
        for (name, values), r in zip(members.items(), found[folder].rows, strict=True):
            rows.append(
                {
                    "name": name,
                    "reference": name in REFERENCES,
                    "family": base.mount.KIND,
                    **{n: values.get(n, _value(base, fields[n][0]) if own else float("nan")) for n in fields},
                    **{k: r.get(k, float("nan")) for k in FIGURES},
                    "status": r["status"],
                    "message": r.get("message", ""),
                }
            )
    fronts = {x: ParetoFront(rows, x, maximize) for x, maximize in TRADE_OFFS}
    swept = list(config.random or config.designs_grid())
    for r in rows:  # a grid design that is one of the references: said so
        same = [q["name"] for q in rows if q["reference"] and q["family"] == r["family"] and not r["reference"]]
        r["same_as"] = next((n for n in same if all(_row(rows, n)[f] == r[f] for f in fields)), None)
    result = {
        "arm": config.design.arm,
        "family": family.KIND,
        "fields": list(fields),
        "swept": swept,
        "rows": rows,
        "fronts": fronts,
    }
    _write_csv(out / "results.csv", rows, list(fields))
    PlotPareto(result, out / "pareto.png")
    (out / "report.md").write_text(DesignReport(result))
    (out / "design.json").write_text(StrictJson(result, indent=1))
    return result


def _row(rows: list[dict], name: str) -> dict:
    """The row of design ``name``."""
    return next(r for r in rows if r["name"] == name)


def _value(config, path: str):
    for part in path.split("."):
        config = getattr(config, part)
    return float(config)


def _write_csv(path: Path, rows: list[dict], fields: list[str]) -> None:
    units = [f"{n} [{FIELD_UNITS[n]}]" for n in fields]
    header = ["name", "reference", "family", *units, *(f"{k} [{u}]" for k, u in FIGURES.items()), "status"]
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        for r in rows:
            w.writerow(
                [
                    r["name"],
                    int(r["reference"]),
                    r["family"],
                    *(r[n] for n in fields),
                    *(r[k] for k in FIGURES),
                    r["status"],
                ]
            )


def ParetoFront(rows: list[dict], x: str, maximize: bool) -> list[str]:
    """The names of the designs no other design beats on both ``x`` (maximized or minimized) and the noise floor
    (minimized), the references included, ordered along ``x``; designs without both figures are left out."""
    pts = [
        (r["name"], r[x] if maximize else -r[x], -r[FLOOR]) for r in rows if np.isfinite(r[x]) and np.isfinite(r[FLOOR])
    ]
    front = [p for p in pts if not any(q[1] >= p[1] and q[2] >= p[2] and (q[1] > p[1] or q[2] > p[2]) for q in pts)]
    return [p[0] for p in sorted(front, key=lambda p: p[1])]


_LABELS = {
    "lowest_mode_hz": "lowest base mode [Hz]",
    "tcp_sag_stretched_mm": "TCP sag at reach, arm stretched [mm]",
    FLOOR: "EE force noise floor [N]",
}
_SHORT = {"lowest_mode_hz": "lowest mode", "tcp_sag_stretched_mm": "TCP sag"}
_MARKERS = {"paper 8 mm plate": ("*", "C3"), "10 mm plate": ("D", "C2"), "paper load cells": ("s", "C1")}


def PlotPareto(result: dict, path=None):
    """The two trade-offs (``TRADE_OFFS``): the designs, their front, the references marked."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
    rows = {r["name"]: r for r in result["rows"]}
    for ax, (x, _) in zip(axes, TRADE_OFFS, strict=True):
        grid = [r for r in result["rows"] if not r["reference"] and np.isfinite(r[x]) and np.isfinite(r[FLOOR])]
        ax.plot([r[x] for r in grid], [r[FLOOR] for r in grid], "o", color="C0", alpha=0.7, label="designs")
        front = [rows[n] for n in result["fronts"][x]]
        ax.plot([r[x] for r in front], [r[FLOOR] for r in front], "-", color="0.4", lw=1, label="front")
        for name, (marker, color) in _MARKERS.items():
            if name in rows and np.isfinite(rows[name][x]):
                ax.plot(rows[name][x], rows[name][FLOOR], marker, color=color, ms=10, label=name)
        ax.set_xlabel(_LABELS[x])
        ax.set_ylabel(_LABELS[FLOOR])
        ax.set_title(f"{result['arm']}, {result['family']}: floor against {_SHORT[x]}")
        ax.legend(fontsize=8)
    return SaveFigure(fig, path)


def _ratio_text(name: str, value: float, ref: float, unit: str, better_high: bool) -> tuple[str, bool]:
    gain = value > ref if better_high else value < ref
    return f"{name} {show(round(value, 3))}{' ' + unit if unit else ''} against {show(round(ref, 3))}", gain


def DesignReport(result: dict) -> str:
    """The study's report (markdown): the designs on the fronts and what each gains and costs against the paper's
    8 mm plate."""
    rows = {r["name"]: r for r in result["rows"]}
    fields = result["swept"]
    lines = [
        f"# Base-sensor design study: {result['arm']} on the {result['family']} family",
        "",
        f"{sum(not r['reference'] for r in result['rows'])} designs and {sum(r['reference'] for r in result['rows'])} "
        "references (of the paper's 8 mm plate, its 10 mm alternative and its load cells), each scored by the "
        "`mount_design` scenario; the table lists the designs on either front (every design when no front can be "
        "drawn: a family without a noise model), then the references. Failed designs: "
        + (
            ", ".join(f"{r['name']} ({r['status']}: {r['message']})" for r in result["rows"] if r["status"] != "ok")
            or "none"
        )
        + ".",
        "",
        "| design | " + " | ".join(fields) + " | floor [N] | lowest mode [Hz] | sag [mm] | strength factor | "
        "insertion estimate RMS [N] | dynamic error [N] | with notch [N] |",
        "|---|" + "---|" * (len(fields) + 7),
    ]
    on_front = list(dict.fromkeys(n for front in result["fronts"].values() for n in front))
    shown = on_front or [r["name"] for r in result["rows"] if not r["reference"]]  # no front: every design
    for name in shown + [n for n in _MARKERS if n in rows and n not in shown]:
        r = rows[name]
        mark = "" if name in on_front or not on_front else " (off the fronts)"
        mark += f" (= {r['same_as']})" if r.get("same_as") else ""
        lines.append(
            f"| {name}{mark} | "
            + " | ".join(show(r[n]) for n in fields)
            + f" | {r[FLOOR]:.4f} | {r['lowest_mode_hz']:.2f} | {r['tcp_sag_stretched_mm']:.3f} | "
            f"{r['strength_factor']:.2f} | {r['insertion_estimate_error_rms_N']:.2f} | "
            f"{r['dynamic_error_std_N']:.1f} | {r['dynamic_error_std_notched_N']:.1f} |"
        )
    ref = rows.get("paper 8 mm plate")
    lines += ["", "## Against the paper's 8 mm plate", ""]
    if ref is None:
        lines.append("(the references were not scored)")
    for name in on_front:
        r = rows[name]
        if ref is None or name == "paper 8 mm plate" or r.get("same_as") == "paper 8 mm plate":
            continue
        gains, costs = [], []
        for key, label, unit, high in (
            ("lowest_mode_hz", "lowest mode", "Hz", True),
            ("tcp_sag_stretched_mm", "TCP sag", "mm", False),
            ("strength_factor", "strength factor", "", True),
            (FLOOR, "noise floor", "N", False),
            ("insertion_estimate_error_rms_N", "insertion estimate RMS", "N", False),
            ("dynamic_error_std_notched_N", "dynamic error with the notch", "N", False),
        ):
            if not (np.isfinite(r[key]) and np.isfinite(ref[key])) or r[key] == ref[key]:
                continue
            text, gain = _ratio_text(label, r[key], ref[key], unit, high)
            (gains if gain else costs).append(text)
        strong = "holds" if r["strength_ok"] == 1.0 else "misses"
        lines.append(
            f"- **{name}** ({strong} the safety factor): gains {'; '.join(gains) or 'nothing'}; "
            f"costs {'; '.join(costs) or 'nothing'}."
        )
    lines += [
        "",
        "Figures: `mount_design`'s module docstring says how each is computed; `results.csv` holds them all.",
        "",
        "![Pareto fronts](pareto.png)",
        "",
    ]
    return "\n".join(lines)


def _scalars(result: dict) -> dict:
    """The study's headline scalars: how many designs, how many on the mode front, the best floor [N]."""
    designs = [r for r in result["rows"] if not r["reference"]]
    floors = [r[FLOOR] for r in designs if np.isfinite(r[FLOOR])]
    return {
        "designs": float(len(designs)),
        "front_size": float(len(result["fronts"]["lowest_mode_hz"])),
        "best_floor_N": float(min(floors)) if floors else float("nan"),
    }


SPEC = StudySpec(
    name="base_sensor_design",
    description="a base sensor's layout over a grid of its family's geometry: Pareto fronts against the paper's",
    config_type=DesignStudyConfig,
    study=lambda config, out, progress, resume: RunDesignStudy(config, out, progress=progress, resume=resume),
    scalars=_scalars,
    metrics=("designs", "front_size", "best_floor_N"),
    result_key="design",
    summary=lambda config, result: DesignReport(result),
)

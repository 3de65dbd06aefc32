"""The misalignment envelope: the largest misalignment per axis below which every insertion succeeds.

Gattringer et al. 2021 §7.2 report it as ±0.25 mm / ±0.2° under position control and
±1 mm / ±1° with admittance, over 287 cycles with random displacements. Here, per axis
(``lateral``: a displacement of magnitude a in a random direction of the TCP's xy plane;
``tilt``: a tilt ±a about the TCP x axis), a magnitude is inside the envelope when every one
of ``samples`` seeded cycles at it succeeds (``diagrams/insertion.py``'s criterion), and the
boundary is found by bisection between a magnitude inside and one outside. Each magnitude's
cycles run through the analysis engine's sweep runner (``OUT/a_<magnitude>/results.csv``,
resumable, one process per core).

Example:
    >>> from diagrams.insertion_envelope import BisectEnvelope
    >>> inside, outside, n = BisectEnvelope(lambda a: a < 0.37, 0.1, 1.0, rel_tol=0.01)
    >>> inside < 0.37 <= outside
    True
"""

from pathlib import Path

import numpy as np

from plants.validation import ConfigError, check_choice

AXES = ("lateral", "tilt")


def EnvelopeCases(axis: str, magnitude: float, samples: int, seed: int) -> list[dict]:
    """``samples`` misalignments of the given magnitude [m or rad], seeded: sweep cases (field -> value)."""
    check_choice("axis", axis, AXES)
    rng = np.random.default_rng([int(seed), int(round(magnitude * 1e7))])
    if axis == "lateral":
        phi = rng.uniform(0.0, 2 * np.pi, samples)
        return [{"dx": float(magnitude * np.cos(p)), "dy": float(magnitude * np.sin(p))} for p in phi]
    return [{"dtheta": float(magnitude * s), "dx": 0.0} for s in rng.choice([-1.0, 1.0], samples)]


def BisectEnvelope(succeeds, inside: float, outside: float, rel_tol: float = 0.1) -> tuple[float, float, int]:
    """Bisects the boundary of ``succeeds(magnitude) -> bool`` between a magnitude that succeeds and one
    that does not, until the bracket is ``rel_tol`` of the outside end wide.

    Returns:
        (largest magnitude found to succeed, smallest found to fail, evaluations).

    Raises:
        ConfigError: if the ends do not bracket the boundary.
    """
    n = 2
    if not succeeds(inside):
        raise ConfigError(f"envelope: the inner end {inside:g} already fails; lower it")
    if succeeds(outside):
        raise ConfigError(f"envelope: the outer end {outside:g} still succeeds; raise it")
    while outside - inside > rel_tol * outside:
        mid = 0.5 * (inside + outside)
        n += 1
        if succeeds(mid):
            inside = mid
        else:
            outside = mid
    return inside, outside, n


def InsertionEnvelope(sensor: str, axis: str, inside: float, outside: float, out, samples: int = 4, seed: int = 0,
                      base: list | None = None, workers: int | None = None, rel_tol: float = 0.1,
                      progress: bool = False) -> dict:  # fmt: skip
    """The envelope of one wrench source along one axis, by sampling plus bisection; JSON-ready.

    Args:
        sensor: ee_ft, load_cells, spoke_plate or none (on the base ``MountForSensor`` picks).
        axis: lateral [m] or tilt [rad].
        inside, outside: A magnitude expected inside and one outside the envelope.
        out: Output folder (one sweep per magnitude tried).
        samples: Cycles per magnitude.
        seed: Seeds the directions.
        base: Extra ``key=value`` overrides of the InsertionScenario for every cycle.
    """
    from diagrams.insertion import MountForSensor
    from diagrams.sweep import RunSweep, SweepSpec

    out = Path(out)
    tried = {}

    def succeeds(a: float) -> bool:
        cases = EnvelopeCases(axis, a, samples, seed)
        first = [f"sensor={sensor}", f"station.mount={MountForSensor(sensor)}"]
        spec = SweepSpec(scenario="insertion", cases=cases, base=[*first, *(base or [])], seed=seed)
        result = RunSweep(spec, out / f"a_{a:.6g}", workers=workers, progress=progress)
        ok = [r["status"] == "ok" and r.get("success") == 1.0 for r in result.rows]
        tried[a] = {"cycles": len(ok), "succeeded": int(sum(ok)),
                    "max_force_N": max(float(r.get("max_force_N", np.nan)) for r in result.rows)}  # fmt: skip
        return all(ok)

    lo, hi, n = BisectEnvelope(succeeds, inside, outside, rel_tol)
    return {"sensor": sensor, "axis": axis, "unit": "m" if axis == "lateral" else "rad", "envelope": lo,
            "first_failure": hi, "magnitudes_tried": n, "samples_per_magnitude": samples,
            "cycles": sum(v["cycles"] for v in tried.values()),
            "tried": {f"{k:.6g}": v for k, v in sorted(tried.items())}}  # fmt: skip

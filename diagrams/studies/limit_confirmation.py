"""The tracking loops' integral-gain limits confirmed by simulation (BSC 2000 and 2001).

``IntegralGainLimit`` (``diagrams/scenarios/tracking.py``) bisects the PID or BSC integral gain
of one joint on the spectral radius of the sampled loop at rest. Here the loop is simulated at
``factors`` x that limit (friction, quantization and noise off, a 1 mrad/s kick), the runs going
through the sweep runner (``OUT/results.csv``, one process per core, each point's linearized
verdict recorded beside its simulated one), and the result is the analysis engine's
``ConfirmedLimit``: the same type as the stability table's rows and the arm's pressing limit.

Examples:
    >>> from basesense.diagrams.scenarios.tracking import ElectricTracking
    >>> from basesense.diagrams.studies.limit_confirmation import ConfirmIntegralGainLimit
    >>> r = ConfirmIntegralGainLimit(ElectricTracking(), "bsc", "out/confirm")  # doctest: +SKIP
    >>> r.agree  # doctest: +SKIP
    True
"""

import copy

from basesense.diagrams.analysis.configs import DumpConfig
from basesense.diagrams.analysis.stability import ConfirmedLimit, ConfirmLimit
from basesense.diagrams.analysis.sweep import RunSweep, SweepSpec
from basesense.diagrams.scenarios.tracking import ElectricTracking, IntegralGainLimit
from basesense.diagrams.scenarios.tracking_scenario import TrackingScenario
from basesense.plants.validation import ConfigError, check_choice

#: Steps of the sweep that confirms a limit: ±2.5 % and ±5 % of it (a limit is confirmed within 5 %).
CONFIRM_FACTORS = (0.95, 0.975, 1.025, 1.05)


def ConfirmIntegralGainLimit(
    scenario: ElectricTracking,
    controller: str,
    out,
    *,
    factors=CONFIRM_FACTORS,
    workers: int = 2,
    duration: float = 1.5,
    progress: bool = False,
) -> ConfirmedLimit:
    """Simulates the loop at rest with the integral gain at ``factors`` x its linearized limit.

    Single-joint tasks only (the swept field is one scalar). Every other field of ``scenario`` is
    kept (it travels to the sweep as YAML, ``DumpConfig``); the run is set to hold its pose with a
    1 mrad/s kick, friction, quantization and noise off, for ``duration`` [s]. Each check's detail
    holds the sweep's status and the linearized verdict at that gain.

    Args:
        scenario: The tracking loop (its task and joint).
        controller: "pid" (the gain is pid_ki_factor, a fraction of Kp·Kd/J) or "bsc" (bsc_ki [1/s]).
        out: Folder of the confirmation sweep.
    """
    check_choice("controller", controller, ("pid", "bsc"))
    if len(scenario.moved_joints()) != 1:
        raise ConfigError("task: the limit confirmation sweeps one joint's gain; use triangle, payload or torque")
    j = scenario.moved_joints()[0]
    limit = float(IntegralGainLimit(scenario, controller)[j])
    key = "pid_ki_factor" if controller == "pid" else "bsc_ki"
    s = copy.deepcopy(scenario)
    s.controller, s.reference, s.kick, s.duration = controller, "hold", 0.001, duration
    s.station.friction_enabled = False
    s.encoder_resolution, s.sensor_noise = [0.0] * 6, [0.0] * 6

    def simulate(values):
        base = DumpConfig(TrackingScenario.Of(s))
        spec = SweepSpec(scenario="tracking", grid={f"family.{key}": values}, base=base, linearize=True)
        rows = RunSweep(spec, out, workers=workers, progress=progress).rows
        return [
            {
                "converged": r["status"] == "ok",
                "diverged": r["status"] == "unstable",
                "status": r["status"],
                "linearized_verdict": r["lin_verdict"],
            }
            for r in rows
        ]

    unit = "factor of Kp·Kd/J" if controller == "pid" else "1/s"
    return ConfirmLimit(
        limit,
        simulate,
        factors,
        parameter=f"{key} (joint {j + 1}) [{unit}]",
        loop=f"{controller.upper()} integral loop, PUMA joint {j + 1} on {s.station.mount_name()}",
    )

"""The admittance law in stiff contact on one axis: where its gains stop being stable.

``AdmittanceLaw`` (``systems/admittance_law.py``) yields to the contact force F = k_env (x_e − x)
(a wall at x_e behind the robot's own compliance, k_env [N/m] the series stiffness); its offset
e commands the position loop G(z) = z⁻¹ (x(k+1) = x_n + e(k)). In free space any M, D > 0 is
stable; in contact the loop closes through k_env and one tick of the position loop, and a
desired inertia M too small for k_env (or a damping too large for M, the explicit Euler's
h·D/M) loses it. The analysis engine (``LinearizeSampled``) gives the poles; the simulation
starts pressed 0.5 mm into the wall and says whether the force decays (K = 0: the admittance
gives way until F = F_ref = 0) or grows.

Examples:
    >>> from basesense.diagrams.scenarios.admittance_contact_loop import (
    ...     AdmittanceContactPoles, AdmittanceContactScenario)
    >>> bool(max(abs(AdmittanceContactPoles(AdmittanceContactScenario(mass=10.0)))) < 1)
    True
"""

from dataclasses import dataclass

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import AffineSystem, LinearSystem, LogVectorOutput, MatrixGain

from basesense.diagrams.analysis.divergence import DivergenceError
from basesense.diagrams.analysis.linearize import LinearizeSampled
from basesense.diagrams.analysis.registry import ScenarioSpec
from basesense.diagrams.analysis.stability import PolesWithoutHeldStates
from basesense.plants.validation import ConfigError, check_duration, check_scalar
from basesense.systems.admittance_law import AdmittanceLaw


@dataclass
class AdmittanceContactScenario:
    """One compliant axis of the admittance law against a wall.

    Attributes:
        mass, damping, stiffness: M [kg], D [N·s/m], K [N/m] of the compliant axis.
        contact_stiffness: k_env [N/m] (the robot's lateral compliance in series with the wall:
            ~0.13 N/µm for the TX90L on its load cells, ``diagrams/scenarios/insertion.py``).
        period: Control period [s] (the paper's 400 µs).
        start_penetration: The nominal pose's depth into the wall at the start [m].
        duration: Simulated time [s] (at most ``MAX_SIMULATED_TIME``, 3600 s).
        divergence_limit: |F| beyond this [N] means diverged.
    """

    mass: float = 10.0
    damping: float = 2e4
    stiffness: float = 0.0
    contact_stiffness: float = 1.3e5
    period: float = 4e-4
    start_penetration: float = 5e-4
    duration: float = 1.0
    divergence_limit: float = 1e6

    def validate(self) -> None:
        """Raises ConfigError naming the first bad field."""
        for name in ("mass", "contact_stiffness", "period", "duration", "divergence_limit"):
            check_scalar(name, getattr(self, name), positive=True)
        check_duration("duration", self.duration)
        for name in ("damping", "stiffness", "start_penetration"):
            check_scalar(name, getattr(self, name), nonnegative=True)


def MakeAdmittanceContactLoop(s: AdmittanceContactScenario):
    """(diagram, handles): admittance -> position loop -> wall -> admittance; output ``force`` (x component)."""
    s.validate()
    b = DiagramBuilder()
    ones = np.ones(6)
    axes = [0, 0, 0, 1, 0, 0]
    law = b.AddNamedSystem(
        "admittance", AdmittanceLaw(ones * s.mass, ones * s.damping, ones * s.stiffness, axes, s.period)
    )
    pick = b.AddNamedSystem("x_offset", MatrixGain(np.eye(6)[[3]]))  # e_x of [θ; p]
    loop = b.AddNamedSystem("position_loop", LinearSystem([[0.0]], [[1.0]], [[1.0]], [[0.0]], s.period))
    # The wall 0 at x_e = -start_penetration (nominal pose x_n = 0): F_x = k (x_e − x), into [τ; f].
    wall = b.AddNamedSystem(
        "wall",
        AffineSystem(
            D=-s.contact_stiffness * np.eye(6)[:, [3]], y0=-s.contact_stiffness * s.start_penetration * np.eye(6)[3]
        ),
    )
    b.Connect(law.GetOutputPort("pose_offset"), pick.get_input_port())
    b.Connect(pick.get_output_port(), loop.get_input_port())
    b.Connect(loop.get_output_port(), wall.get_input_port())
    b.Connect(wall.get_output_port(), law.GetInputPort("measured_wrench"))
    b.ExportOutput(wall.get_output_port(), "force")
    log = LogVectorOutput(wall.get_output_port(), b)
    return b.Build(), {"law": law, "log": log}


def AdmittanceContactPoles(s: AdmittanceContactScenario) -> np.ndarray:
    """The loop's poles (z) from ``LinearizeSampled``, the five position-controlled axes' states dropped
    (exact unit rows and columns of A: they neither move nor act)."""

    diagram, _ = MakeAdmittanceContactLoop(s)
    ctx = diagram.CreateDefaultContext()
    return PolesWithoutHeldStates(LinearizeSampled(diagram, ctx, [], ["force"], jacobian="central_difference").A)


def SimulateAdmittanceContact(s: AdmittanceContactScenario) -> dict:
    """Runs the loop from the pressed start; JSON-ready: diverged, converged (the force decayed 100-fold)."""
    diagram, hd = MakeAdmittanceContactLoop(s)
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    diverged, t = False, 0.0
    while t < s.duration - 1e-12:
        t = min(s.duration, t + 250 * s.period)
        sim.AdvanceTo(t)
        f = diagram.GetOutputPort("force").Eval(ctx)[3]
        if not np.isfinite(f) or abs(f) > s.divergence_limit:
            diverged = True
            break
    F = np.abs(hd["log"].FindLog(ctx).data()[3])
    k = max(3, F.size // 10)
    return {
        "diverged": diverged,
        "converged": bool(not diverged and F[-k:].max() < 1e-2 * F[:k].max()),
        "time_s": float(t),
        "max_abs_force_N": float(F.max()),
        "final_force_N": float(F[-1]),
    }


def _run(config: AdmittanceContactScenario) -> dict:
    m = SimulateAdmittanceContact(config)
    if m["diverged"]:
        raise DivergenceError(
            f"simulation diverged: the wall force left ±{config.divergence_limit:g} N within {config.duration:g} s"
        )
    return {
        "spectral_radius": float(np.max(np.abs(AdmittanceContactPoles(config)))),
        "converged": float(m["converged"]),
    }


def _operating_point(config: AdmittanceContactScenario, continuous: bool):
    if continuous:
        raise ConfigError("admittance_contact_loop: the loop is sampled (the law's period); no continuous build")
    diagram, _ = MakeAdmittanceContactLoop(config)
    return diagram, diagram.CreateDefaultContext()


SPEC = ScenarioSpec(
    name="admittance_contact_loop",
    description="one compliant axis of the admittance law against a wall (its limit: the explicit damping bound)",
    config_type=AdmittanceContactScenario,
    run=_run,
    operating_point=_operating_point,
    units={"force": ["N·m"] * 3 + ["N"] * 3},
    metrics=("spectral_radius", "converged"),
    default_outputs=("force[3]",),
)

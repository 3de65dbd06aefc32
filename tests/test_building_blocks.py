"""The public builders, used as a notebook user would: against the plant's ground truth.

A known force pushes on the TCP of the TCP-down TX90L held by its joint loop; each base source's
estimate (``AddBaseSensorWrenchEstimate``) must read it, tared at rest before the push. The
README's "Ten lines" block and the documentation's "A diagram by hand" run here as written.
"""

import re
from pathlib import Path

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from basesense.diagrams.scenarios.insertion import R_WTCP
from basesense.plants.applied_wrench import AddStepWrenchOnTcp
from basesense.plants.station import MakeStation, StationConfig
from basesense.plants.validation import ConfigError
from basesense.systems.admittance_inner_loop import AddAdmittanceInnerLoop, AdmittanceInnerLoopConfig
from basesense.systems.arm_model import ArmModel
from basesense.systems.base_sensor_wrench_estimate import AddBaseSensorWrenchEstimate, BaseSensorWrenchEstimateConfig
from basesense.systems.differential_ik import SolvePose
from basesense.systems.ee_wrench_solver import REDUCED_ROWS, ContactForceEEWrench, FullEEWrench

ROOT = Path(__file__).resolve().parents[1]
PUSH_N = np.array([30.0, -20.0, 40.0])  # on the TCP, in W, from T_ON
T_ON, T_TARE, T_END = 0.3, 0.25, 0.8


def _push_run(mount: str, source: str, window_mean: float | None = None):
    """(estimate F_E_B at T_END, the plant's true base-wrench change from T_TARE to T_END, p_BoEo_B); with
    ``window_mean`` [s], the estimate's mean over that window after T_END instead (no truth)."""
    model = ArmModel("tx90l")
    q0 = SolvePose(model, [0.75, 0.0, 0.35], R_WTCP, [0.0, 0.6, 1.6, 0.0, 0.9, 0.0])
    station = MakeStation(StationConfig(arm="tx90l", mount=mount, friction_enabled=False, q0=q0.tolist()))
    b = DiagramBuilder()
    sd = b.AddNamedSystem("station", station.diagram)
    AddStepWrenchOnTcp(b, sd, station, F_W=np.r_[0.0, 0.0, 0.0, PUSH_N], t_on=T_ON)
    estimate = AddBaseSensorWrenchEstimate(
        b, sd, station, model=model, config=BaseSensorWrenchEstimateConfig(source=source, tare_time=T_TARE)
    )  # a pure force through the TCP (contact_point 0)
    zero = b.AddSystem(ConstantVectorSource(np.zeros(6)))
    p_ref = b.AddSystem(ConstantVectorSource(_tcp(model, q0)))
    ff = b.AddSystem(ConstantVectorSource(model.inverse_dynamics(q0)[1]))
    # Position control only (no compliant axis): the arm holds its pose against the push.
    AddAdmittanceInnerLoop(
        b,
        sd,
        station,
        model=model,
        config=AdmittanceInnerLoopConfig(axes=[0.0] * 6),
        measured_wrench=zero.get_output_port(),
        position_reference=p_ref.get_output_port(),
        feedforward_torque=ff.get_output_port(),
        R_WE=R_WTCP,
        q_start=q0,
    )
    diagram = b.Build()
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    station.SetInitialState(ctx, q0=q0, mount_at_rest=True)

    def read(port):
        return port.Eval(port.get_system().GetMyContextFromRoot(ctx)).copy()

    sim.AdvanceTo(T_TARE)
    before = read(sd.GetOutputPort("true_base_wrench"))
    sim.AdvanceTo(T_END)
    p = read(estimate.systems["model_tcp"].get_output_port())
    if window_mean is None:
        return read(estimate.wrench), read(sd.GetOutputPort("true_base_wrench")) - before, p
    F_sum, steps = np.zeros(6), int(round(window_mean / station.config.time_step))
    for k in range(1, steps + 1):  # the mean over the window, one plant step at a time
        sim.AdvanceTo(T_END + k * station.config.time_step)
        F_sum += read(estimate.wrench)
    return F_sum / steps, None, p


def _tcp(model, q):
    model.set_q(q)
    return model.p_BoEo()


def test_six_axis_estimate_reads_a_known_push_on_the_tcp():
    F, dF_true, p = _push_run("six_axis", "six_axis")
    # The stiff plate barely deflects: the estimate is the push (a pure force: no moment about Eo).
    # Tolerances: 0.1 N / 0.02 N·m sensor noise and the plate's small tilt under the push.
    np.testing.assert_allclose(F[3:], PUSH_N, atol=0.5)
    np.testing.assert_allclose(F[:3], 0.0, atol=0.2)
    np.testing.assert_allclose(F, FullEEWrench(dF_true, p), atol=0.5)  # the chain is exact on the truth


@pytest.mark.parametrize("mount", ["load_cells", "spoke_plate"])
def test_reduced_estimate_reads_the_push_from_the_sensors_own_plane(mount):
    """A reduced sensor reads (f_Bz, M_Bx, M_By) about its own point Bs: the load cells (eq. 2) see the
    moments about their plane, ``cell_depth`` below Bo (M_x - d f_y, M_y + d f_x), the plate about its
    mid-plane. Solved with the lever arms from Bs, the estimate is the push; solved from Bo, the load cells
    read the lateral components (z + d)/z = 1.14x too high at this TCP (z = 0.35 m above Bo)."""
    F, dF_true, p = _push_run(mount, mount)
    p_BoBs = StationConfig(mount=mount).mount.p_BoBs_B()
    h = dF_true[list(REDUCED_ROWS)] + np.r_[0.0, np.cross(-p_BoBs, dF_true[3:])[:2]]  # about Bs
    # Tolerance: the bridges' noise and ADC quantization through the calibration, and the mount's ringing
    # at 9-80 Hz, both seen by the estimate at one instant (measured residuals 0.1-0.8 N).
    np.testing.assert_allclose(F[3:], ContactForceEEWrench(h, p - p_BoBs, np.zeros(3))[3:], atol=1.0)


@pytest.mark.parametrize("mount", ["load_cells", "spoke_plate"])
def test_reduced_estimate_reads_the_push_itself(mount):
    """Averaged over 0.5 s (4.5 periods of the base's 9 Hz lateral mode, which the step excites with a
    few N), the estimate is the push. Read from Bo instead of the sensor's plane, the load cells would give
    the lateral components (z + d)/z = 1.14x: 4 N high on the 30 N (measured on the old code: 34.3 N, -22.7 N)."""
    F, _, p = _push_run(mount, mount, window_mean=0.5)
    assert abs(p[2] - 0.35) < 0.06  # the TCP's height above Bo, as the docstring's 1.14x assumes
    # Tolerance: a mode's residual over a partial period (< 4 % of its few-N amplitude), the noise's mean
    # (< 0.1 N) and the base's tilt under the push (~1e-5 rad: the arm's weight moves ~0.01 N·m).
    np.testing.assert_allclose(F[3:], PUSH_N, atol=0.8)


def test_a_source_the_mount_cannot_feed_is_refused():
    station = MakeStation(StationConfig(arm="tx90l", mount="six_axis"))
    b = DiagramBuilder()
    sd = b.AddNamedSystem("station", station.diagram)
    with pytest.raises(ConfigError, match="source: 'load_cells' reads the load_cells mount"):
        AddBaseSensorWrenchEstimate(b, sd, station, model=ArmModel("tx90l"), config=BaseSensorWrenchEstimateConfig())
    with pytest.raises(ConfigError, match="needs the true_ee_wrench port"):
        AddBaseSensorWrenchEstimate(
            b, sd, station, model=ArmModel("tx90l"), config=BaseSensorWrenchEstimateConfig(source="ee_ft")
        )


def _python_block(path, heading: str) -> str:
    text = (ROOT / path).read_text()
    return re.search(r"```python\n(.*?)```", text[text.index(heading) :], re.S).group(1)


def test_the_getting_started_diagram_by_hand_runs_and_reads_the_push():
    code = _python_block("docs/getting-started.md", "## A diagram by hand")
    namespace: dict = {}
    exec(compile(code, "docs/getting-started.md", "exec"), namespace)  # noqa: S102 - the page's own example
    F, push = namespace["F_estimate"], namespace["push"]
    np.testing.assert_allclose(F[3:], push, atol=0.03 * np.linalg.norm(push))


def test_the_readme_ten_lines_are_ten_and_the_base_wrench_matches_the_independent_computation():
    code = _python_block("README.md", "## Ten lines")
    assert len([line for line in code.splitlines() if line.strip()]) <= 10
    namespace: dict = {}
    exec(compile(code, "README.md", "exec"), namespace)  # noqa: S102 - the README's own example
    metrics = namespace["metrics"]
    measured, expected = np.array(metrics["base_wrench_measured"]), np.array(metrics["base_wrench_expected"])
    # The static scenario's own bound (its docstring): the settled plant against numpy kinematics, 1e-3 relative.
    assert np.linalg.norm(measured - expected) < 1e-3 * np.linalg.norm(expected)
    assert metrics["arm"] == "tx90l" and metrics["mount"] == "load_cells"

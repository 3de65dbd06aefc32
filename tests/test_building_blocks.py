"""The public builders, used as a notebook user would: against the plant's ground truth.

A known force pushes on the TCP of the TCP-down TX90L held by its joint loop; each base source's
estimate (``AddBaseSensorWrenchEstimate``) must read it, tared at rest before the push. The
README's "Ten lines" block runs here as written.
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
from basesense.plants.mount_load_cells import LoadCellMountConfig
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


def _push_run(mount: str, source: str):
    """(estimate F_E_B at T_END, the plant's true base-wrench change from T_TARE to T_END, p_BoEo_B)."""
    model = ArmModel("tx90l")
    q0 = SolvePose(model, [0.75, 0.0, 0.35], R_WTCP, [0.0, 0.6, 1.6, 0.0, 0.9, 0.0])
    station = MakeStation(StationConfig(arm="tx90l", mount=mount, friction_enabled=False, q0=q0.tolist()))
    b = DiagramBuilder()
    sd = b.AddNamedSystem("station", station.diagram)
    AddStepWrenchOnTcp(b, sd, station, np.r_[0.0, 0.0, 0.0, PUSH_N], T_ON)
    estimate = AddBaseSensorWrenchEstimate(b, sd, station, model, BaseSensorWrenchEstimateConfig(
        source=source, tare_time=T_TARE))  # a pure force through the TCP (contact_point 0)
    zero = b.AddSystem(ConstantVectorSource(np.zeros(6)))
    p_ref = b.AddSystem(ConstantVectorSource(_tcp(model, q0)))
    ff = b.AddSystem(ConstantVectorSource(model.inverse_dynamics(q0)[1]))
    # Position control only (no compliant axis): the arm holds its pose against the push.
    AddAdmittanceInnerLoop(b, sd, station, model, AdmittanceInnerLoopConfig(axes=[0.0] * 6), zero.get_output_port(),
                           p_ref.get_output_port(), ff.get_output_port(), R_WTCP, q0)  # fmt: skip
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
    return read(estimate.wrench), read(sd.GetOutputPort("true_base_wrench")) - before, p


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
def test_reduced_estimate_solves_what_the_sensor_physically_sees(mount):
    """A reduced sensor reads (f_Bz, M_Bx, M_By) of the plant's true base wrench, except that the load cells
    (eq. 2) see the moments about their own plane, ``cell_depth`` below Bo: M_x - d f_y, M_y + d f_x. The
    compliant bases tilt under the push, so the truth is not the rigid-base statics of the push; the
    estimate must be the solver applied to what the sensor sees."""
    F, dF_true, p = _push_run(mount, mount)
    h = dF_true[list(REDUCED_ROWS)]
    if mount == "load_cells":
        d = LoadCellMountConfig().cell_depth
        h = h + np.array([0.0, -d * dF_true[4], d * dF_true[3]])
    expected = ContactForceEEWrench(h, p, np.zeros(3))
    # Tolerance: the bridges' noise and ADC quantization through the calibration, and the mount's ringing
    # at 9-80 Hz, both seen by the estimate at one instant (measured residuals 0.1-0.8 N).
    np.testing.assert_allclose(F[3:], expected[3:], atol=1.0)
    assert abs(F[5] - PUSH_N[2]) < 0.02 * abs(PUSH_N[2])  # f_Bz is the vertical push itself


def test_a_source_the_mount_cannot_feed_is_refused():
    station = MakeStation(StationConfig(arm="tx90l", mount="six_axis"))
    b = DiagramBuilder()
    sd = b.AddNamedSystem("station", station.diagram)
    with pytest.raises(ConfigError, match="source: 'load_cells' reads the load_cells mount"):
        AddBaseSensorWrenchEstimate(b, sd, station, ArmModel("tx90l"), BaseSensorWrenchEstimateConfig())
    with pytest.raises(ConfigError, match="needs the true_ee_wrench port"):
        AddBaseSensorWrenchEstimate(b, sd, station, ArmModel("tx90l"), BaseSensorWrenchEstimateConfig(source="ee_ft"))


def test_the_readme_ten_lines_run_and_read_the_push():
    text = (ROOT / "README.md").read_text()
    section = text[text.index("## Ten lines"):]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    namespace: dict = {}
    exec(compile(code, "README.md", "exec"), namespace)  # noqa: S102 - the README's own example
    F, push = namespace["F_estimate"], namespace["push"]
    np.testing.assert_allclose(F[3:], push, atol=0.03 * np.linalg.norm(push))

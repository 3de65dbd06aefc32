"""EE wrench from base wrench (Gattringer eqs. 22-27): against the plant, Drake's Shift and the KKT system."""

import numpy as np
import pytest
from pydrake.multibody.math import SpatialForce

from basesense.systems.ee_wrench_solver import (
    ContactForceEEWrench,
    DrakeOrderWeights,
    EEWrenchSolver,
    FullEEWrench,
    MinimumNormEEWrench,
    ReducedMap,
    ShiftMatrix,
)
from tests.locked_arm import LockedArm

RNG = np.random.default_rng(7)


def test_shift_matrix_is_drakes_spatial_force_shift():
    for _ in range(5):
        F, p = RNG.standard_normal(6), RNG.standard_normal(3)
        # F at Eo moved to Bo: Drake's Shift takes the offset from the old point to the new one.
        moved = SpatialForce(F[:3], F[3:]).Shift(-p).get_coeffs()
        np.testing.assert_allclose(ShiftMatrix(p) @ F, moved, atol=1e-12)


def test_the_plant_transmits_an_ee_wrench_to_the_base_as_the_shift_says():
    """Locked TX90L on the ideal sensor: Δ true_base_wrench = T(p_BoEo) F_E for a wrench applied at the TCP."""
    arm = LockedArm()
    F_E = np.array([1.0, -2.0, 0.5, 30.0, -20.0, -50.0])
    arm.apply(np.zeros(6))
    before = arm.port("true_base_wrench")
    arm.apply(F_E)
    delta = arm.port("true_base_wrench") - before
    p = arm.p_WTcp()
    np.testing.assert_allclose(delta, ShiftMatrix(p) @ F_E, atol=1e-6)
    np.testing.assert_allclose(FullEEWrench(delta, p), F_E, atol=1e-6)
    # Reduced sensor, pure force through the TCP: exact.
    F_force = np.concatenate([np.zeros(3), F_E[3:]])
    h_red = (ShiftMatrix(p) @ F_force)[[5, 0, 1]]
    np.testing.assert_allclose(ContactForceEEWrench(h_red, p, np.zeros(3)), F_force, atol=1e-9)


def test_minimum_norm_solution_solves_the_kkt_system_of_eq_24():
    w = DrakeOrderWeights()
    assert w.tolist() == [50.0, 50.0, 50.0, 1.0, 1.0, 1.0]
    for _ in range(5):
        p, h = RNG.uniform(-1, 1.5, 3), RNG.standard_normal(3) * 50
        A = ReducedMap(p)
        F = MinimumNormEEWrench(h, p)
        np.testing.assert_allclose(A @ F, h, atol=1e-9)
        # Independent: min ½ Fᵀ W F s.t. A F = h  <=>  [W Aᵀ; A 0] [F; λ] = [0; h].
        K = np.block([[np.diag(w), A.T], [A, np.zeros((3, 3))]])
        F_kkt = np.linalg.solve(K, np.concatenate([np.zeros(6), h]))[:6]
        np.testing.assert_allclose(F, F_kkt, atol=1e-9)


def test_what_the_reduced_sensor_cannot_see():
    """The EE vertical moment and lateral forces along the lever arm map to zero: A has a 3-D null space."""
    p = np.array([0.9, 0.2, 0.6])
    A = ReducedMap(p)
    assert np.linalg.matrix_rank(A) == 3
    M_z = np.array([0, 0, 1.0, 0, 0, 0])
    assert np.allclose(A @ M_z, 0)  # a pure EE torque about the vertical is invisible
    f_x = np.array([0, 0, 0, 1.0, 0, 0])
    tilt = np.cross(p, [1.0, 0, 0])  # moment of f_x about Bo
    assert np.allclose(A @ f_x, [0, tilt[0], tilt[1]])  # seen only as a moment, mixed with EE tilt
    with pytest.raises(np.linalg.LinAlgError):
        # A contact point at the sensor's height: lateral forces make no moment about Bo's x, y axes.
        ContactForceEEWrench(np.ones(3), np.array([1.0, 0.0, 0.0]), np.zeros(3))


def test_solver_system_ports_and_modes():

    p = np.array([0.8, -0.3, 0.7])
    F = np.array([0.0, 0.0, 0.0, 5.0, -8.0, -30.0])
    for mode, inp, value in (
        ("full", "base_wrench", ShiftMatrix(p) @ F),
        ("contact_point", "h_B_red", (ShiftMatrix(p) @ F)[[5, 0, 1]]),
    ):
        solver = EEWrenchSolver(mode)
        ctx = solver.CreateDefaultContext()
        solver.GetInputPort(inp).FixValue(ctx, value)
        solver.GetInputPort("p_BoEo_B").FixValue(ctx, p)
        np.testing.assert_allclose(solver.GetOutputPort("F_E_B").Eval(ctx), F, atol=1e-9)
    with pytest.raises(ValueError, match="mode"):
        EEWrenchSolver("nope")


def test_a_reduced_sensor_reading_about_a_point_away_from_bo_is_solved_from_that_point():
    """The load cells read their moments about their own plane, Bs, 60 mm above Bo here. A pure force through a
    known contact at the EE, its reading formed by hand (M_Bs = p_BsEo × f, f_z: no Shift matrix), comes back exactly
    from the solver told where Bs is; told Bs = Bo, the solver's lever arms are 60 mm too long and the force wrong."""
    p_BoBs = np.array([0.0, 0.0, 0.06])
    p_BoEo = np.array([0.8, -0.3, 0.7])
    f = np.array([5.0, -8.0, -30.0])
    M_Bs = np.cross(p_BoEo - p_BoBs, f)
    h = np.array([f[2], M_Bs[0], M_Bs[1]])
    F = np.r_[np.zeros(3), f]  # the contact at Eo: no EE moment

    def solve(p_BoBs_B):
        solver = EEWrenchSolver("contact_point", p_BoBs_B=p_BoBs_B)
        ctx = solver.CreateDefaultContext()
        solver.GetInputPort("h_B_red").FixValue(ctx, h)
        solver.GetInputPort("p_BoEo_B").FixValue(ctx, p_BoEo)
        return solver.GetOutputPort("F_E_B").Eval(ctx)

    np.testing.assert_allclose(solve(p_BoBs), F, atol=1e-9)  # 1e-9 N: a 3x3 solve's rounding
    assert np.abs(solve(np.zeros(3)) - F).max() > 0.5  # N: the 60 mm is not a rounding matter

"""Mount frequencies: simulated ringdown vs linearized eigenvalue; beam-theory strains."""

import numpy as np
import pytest

from basesense.plants.arm_specs import arm_spec
from basesense.plants.chain_kinematics import arm_com, link_poses
from basesense.plants.mount_load_cells import LoadCellMountConfig, cell_forces
from basesense.plants.mount_modes import MountModes, MountRingdown
from basesense.plants.mount_six_axis import SixAxisMountConfig
from basesense.plants.mount_spoke_plate import SpokePlateMountConfig

CASES = [
    ("puma560", SixAxisMountConfig()),
    ("tx90l", SixAxisMountConfig()),
    ("tx90l", LoadCellMountConfig()),
    ("tx90l", SpokePlateMountConfig()),
    ("puma560", SpokePlateMountConfig()),
]


@pytest.mark.parametrize("arm,cfg", CASES, ids=[f"{a}-{type(c).__name__}" for a, c in CASES])
def test_ringdown_matches_linearization(arm, cfg):
    q = np.array([0.2, 0.5, -0.3, 0.0, 0.4, 0.0])
    modes = MountModes(arm, cfg, q)
    f_lin = modes.damped_frequencies_hz()[0]
    f_ring = MountRingdown(modes, time_step=2e-5)
    assert abs(f_ring - f_lin) / f_lin < 0.05


def test_spoke_plate_low_mode_matters_and_six_axis_is_stiff():
    q = np.zeros(6)
    assert MountModes("tx90l", SpokePlateMountConfig(), q).lowest_frequency_hz() < 20.0
    assert MountModes("puma560", SixAxisMountConfig(), q).lowest_frequency_hz() > 150.0


def test_rocking_mode_closed_form_load_cells():
    # A point mass high above the cells rocks about y: ω² = (k_ry - m g h) / (I + m h²)
    # once the lateral springs are made rigid; compare with the linearized model.
    cfg = LoadCellMountConfig(transverse_stiffness=1e10, top_mass=1e-3, cell_depth=0.0)
    modes = MountModes("tx90l", cfg, np.zeros(6))
    # Independent: numpy mass properties of the upright TX90L.

    spec = arm_spec("tx90l")
    m, p = arm_com(spec, np.zeros(6), np.eye(4))
    X = link_poses(spec, np.zeros(6), np.eye(4))
    Iyy = 0.0
    bodies = [spec.base, *spec.links] + [f.link for f in spec.fixed_frames if f.link]
    names = [spec.base.name] + [lk.name for lk in spec.links] + [f.name for f in spec.fixed_frames if f.link]
    c = cfg.p_BoCo_B()
    for name, body in zip(names, bodies, strict=True):
        r = X[name][:3, :3] @ body.p_LoLcm_L + X[name][:3, 3] - c
        Iyy += body.I_Lcm_F[1, 1] + body.mass * (r[0] ** 2 + r[2] ** 2)
    k_ry = cfg.stiffness().rotational[1]
    h = p[2] - c[2]
    # x-offset of the COM couples rocking with vertical motion; keep it small in this check.
    assert abs(p[0] - c[0]) < 0.05
    omega = np.sqrt((k_ry - m * 9.81 * h) / Iyy)
    f_closed = omega / 2 / np.pi
    nearest = min(modes.natural_frequencies_hz(), key=lambda f: abs(f - f_closed))
    # 0.1 % (measured: 3e-5): what the closed form leaves out, the COM's x offset coupling rocking with vertical
    # motion (< 5 cm here, a second-order shift); the neighbouring mode lies 14 % away, which a 10 % bound let match.
    assert nearest == pytest.approx(f_closed, rel=1e-3), (f_closed, modes.natural_frequencies_hz())


def test_spoke_gauge_strain_closed_form():
    # Pure vertical hub force F: the hub translates without turning; each spoke is a guided
    # cantilever carrying F/4 with bending moment M(s) = (F/4)(L/2 - s).
    cfg = SpokePlateMountConfig()
    F = 1000.0
    kz = cfg.stiffness().translational[2]
    twist = np.array([0, 0, F / kz, 0, 0, 0])
    eps = cfg.gauge_strain_matrix() @ twist
    L, s, t, w, E = cfg.spoke_length, cfg.gauge_distance, cfg.thickness, cfg.spoke_width, cfg.youngs_modulus
    M = F / 4 * (L / 2 - s)
    eps_closed = M * (t / 2) / (E * w * t**3 / 12)
    np.testing.assert_allclose(np.abs(eps), eps_closed, rtol=1e-9)
    np.testing.assert_allclose(eps[0::2], -eps[1::2])  # top and bottom opposite
    # Vertical stiffness: four guided cantilevers, 12 E I / L³ each.
    assert kz == pytest.approx(4 * 12 * E * (w * t**3 / 12) / L**3, rel=1e-12)


def test_cell_forces_statics():
    cfg = LoadCellMountConfig()
    tau, f = np.array([30.0, -50.0, 4.0]), np.array([10.0, -20.0, 1200.0])
    cells = cell_forces(cfg, tau, f)
    r = cfg.cell_positions_B() - cfg.p_BoCo_B()
    # Upward cell forces on the plate reproduce f_z and the tilt moments; transverse the rest.
    assert cells[:, 0].sum() == pytest.approx(f[2])
    assert (r[:, 1] * cells[:, 0]).sum() == pytest.approx(tau[0])
    assert (-r[:, 0] * cells[:, 0]).sum() == pytest.approx(tau[1])
    assert -cells[:, 1].sum() == pytest.approx(f[0]) and -cells[:, 2].sum() == pytest.approx(f[1])
    assert (-(r[:, 0] * cells[:, 2] - r[:, 1] * cells[:, 1])).sum() == pytest.approx(tau[2])

"""The base sensors' strength under Gattringer's Table 2 against independent beam theory and statics, and the
plate's stiffness against thickness (the t³ bending law of its beam model)."""

import numpy as np
import pytest

from basesense.plants.mount_load_cells import LoadCellMountConfig
from basesense.plants.mount_spoke_plate import SpokePlateMountConfig
from basesense.plants.mount_strength import LOAD_CASES, LoadCase, LoadCellLoads, SpokeEndStresses, SpokePlateStress


def _bending(plate):
    E, L, t, w = plate.youngs_modulus, plate.spoke_length, plate.thickness, plate.spoke_width
    return E * w * t**3 / 12, L, t, w


@pytest.mark.parametrize("thickness", [0.006, 0.008, 0.010])
def test_weight_case_is_four_fixed_guided_beams(thickness):
    """A pure f_z pushes the hub down without turning it (four-fold symmetry): each spoke is a beam clamped at the
    ring and guided at the hub, F = f_z/4, end moments F L / 2, surface stress 6M/(w t²) = 3 F L /(w t²)."""
    plate = SpokePlateMountConfig(thickness=thickness)
    _, L, t, w = _bending(plate)
    stress = SpokePlateStress(plate, (LoadCase("weight", 1500.0),))
    assert stress.peak_von_mises == pytest.approx(3 * (1500.0 / 4) * L / (w * t**2), rel=1e-9)


def test_moment_case_against_an_independent_spoke_root_computation():
    """M_x = 700 N·m turns the hub by θ about x: the spokes along ±y bend with end deflection θ r and slope θ
    (surface stress at the hub end E (t/2) θ (6r/L² + 4/L), Hermite curvature), the spokes along ±x twist
    (τ = G t θ / L, von Mises √3 τ); θ = M / k_rx with k_rx = 2 EI (12r²/L³ + 12r/L² + 4/L) + 2 G J / L. The
    f_z of the case adds 3 F L/(w t²) on every spoke (with opposite signs at the two ends of a spoke)."""
    plate = SpokePlateMountConfig()
    EI, L, t, w = _bending(plate)
    r, G = plate.hub_radius, plate.shear_modulus
    J = (1 - 0.63 * t / w) / 3 * w * t**3
    k_rx = 2 * EI * (12 * r**2 / L**3 + 12 * r / L**2 + 4 / L) + 2 * G * J / L
    assert plate.stiffness().rotational[0] == pytest.approx(k_rx, rel=1e-12)
    theta = 700.0 / k_rx
    sigma_bend = plate.youngs_modulus * 0.5 * t * theta * (6 * r / L**2 + 4 / L)
    sigma_weight = 3 * (1500.0 / 4) * L / (w * t**2)
    tau = G * t * theta / L
    expected = max(sigma_bend + sigma_weight, np.sqrt(sigma_weight**2 + 3 * tau**2))
    stress = SpokePlateStress(plate, (LoadCase("weight and M_x", 1500.0, M_x=700.0),))
    assert stress.peak_von_mises == pytest.approx(expected, rel=1e-9)
    assert stress.peak_at[1].end == "hub"
    # The spokes along ±x carry M_x in torsion alone (no f_z in this case): τ = G t θ / L, no normal stress.
    x_spoke = [s for s in SpokeEndStresses(plate, np.r_[0, 0, 0, 700.0, 0, 0]) if s.spoke == 0]
    for s in x_spoke:
        assert abs(s.torsion_shear) == pytest.approx(tau, rel=1e-9)
        assert abs(s.bending_out_of_plane) + abs(s.axial) + abs(s.bending_in_plane) < 1e-6 * tau
        assert s.von_mises == pytest.approx(np.sqrt(3) * tau, rel=1e-9)
    # K_t scales it.
    assert SpokePlateStress(plate, LOAD_CASES[1:2], 1.5).peak_von_mises == pytest.approx(1.5 * expected, rel=1e-9)


def test_plate_stiffness_follows_the_cube_of_thickness():
    """Out of plane the spokes bend (EI ∝ w t³): k_z ∝ t³ exactly; k_rx's bending part too, its torsion part
    G J / L with J = β w t³, β = (1 - 0.63 t/w)/3; in plane (EA, t w³) the stiffness goes as t."""
    ref = SpokePlateMountConfig(thickness=0.008)
    for t in (0.006, 0.010, 0.012):
        plate = SpokePlateMountConfig(thickness=t)
        ratio = t / ref.thickness
        assert plate.stiffness().translational[2] == pytest.approx(ref.stiffness().translational[2] * ratio**3)
        assert plate.stiffness().translational[0] == pytest.approx(ref.stiffness().translational[0] * ratio)
        EI, L, _, w = _bending(plate)
        r, G = plate.hub_radius, plate.shear_modulus
        torsion = 2 * G * (1 - 0.63 * t / w) / 3 * w * t**3 / L
        bending = plate.stiffness().rotational[0] - torsion
        EI0, *_ = _bending(ref)
        bending0 = 2 * EI0 * (12 * r**2 / L**3 + 12 * r / L**2 + 4 / L)
        assert bending == pytest.approx(bending0 * ratio**3, rel=1e-12)


def test_cell_loads_by_statics():
    """The three cells are statically determinate in (f_z, M_x, M_y): eq. (2) inverted, Θ1⁻¹ (f_Bz, M_Bx, M_By),
    for each case with each moment's sign, gives the compressions."""
    cells = LoadCellMountConfig()
    loads = LoadCellLoads(cells, LOAD_CASES)
    comp = []
    for case in LOAD_CASES:
        for s in (1, -1):
            comp.append(np.linalg.solve(cells.theta1(), [-case.f_z, s * case.M_x, s * case.M_y]))
    comp = np.array(comp)
    assert loads.peak_compression == pytest.approx(comp.max(), rel=1e-12)
    assert loads.least_compression == pytest.approx(comp.min(), rel=1e-12)
    assert loads.rating_fraction == pytest.approx(max(comp.max(), -comp.min()) / cells.rated_force)
    assert loads.peak_transverse == pytest.approx(0.0, abs=1e-9)  # Table 2 has no lateral force

"""The plate FE model of the spoke plate (the calibration's design compliance) against closed forms."""

import dataclasses

import numpy as np
import pytest

from basesense.plants.mount_load_cells import PSD_S1_RATED_DEFLECTION, LoadCellMountConfig
from basesense.plants.mount_spoke_plate import SpokePlateMountConfig
from basesense.plants.spoke_plate_fe import PlateOutOfPlaneStiffness, SpokeHubStiffness
from basesense.plants.validation import ConfigError

E, T, W = 210e9, 0.008, 0.05  # steel, the plate's thickness and spoke width [Pa, m, m]


def _spoke(length, *, G, nx, ny=16, hub_radius=0.0):
    return SpokeHubStiffness(
        length=length, width=W, thickness=T, hub_radius=hub_radius, youngs_modulus=E, shear_modulus=G, nx=nx, ny=ny
    )


def test_bending_without_poisson_is_timoshenko_guided_cantilever():
    # ν = 0 (G = E/2): a strip bent across its width is a beam, E I = D w. The hub edge moved without turning is a
    # clamped-guided beam, 12 E I / (L³ (1 + Φ)) with Φ = 12 E I / (κ G A L²). 0.2 %: the mesh's error (48 x 16
    # elements measured 0.04 %).
    L, G = 0.12, E / 2
    I_y, A = W * T**3 / 12, W * T
    phi = 12 * E * I_y / (5 / 6 * G * A * L**2)
    k = _spoke(L, G=G, nx=48)
    assert k[0, 0] == pytest.approx(12 * E * I_y / (L**3 * (1 + phi)), rel=2e-3)


def test_torsion_away_from_the_ends_is_saint_venant():
    # Two spokes' torsional compliances differ by their extra length over G J with Saint-Venant's J = β w t³,
    # β = (1 - 0.63 t/w)/3 (the clamped ends' warping restraint is the same in both and cancels). Mindlin's plate
    # with κ = 5/6 reproduces it; 0.5 %: the mesh across the edges' boundary layer (t/√10 wide; 24 elements across
    # measured 0.26 %, 12 measured 1.0 %).
    G = 81e9
    k1, k2 = (_spoke(L, G=G, nx=int(round(L / 0.005)), ny=24)[1, 1] for L in (0.2, 0.4))
    J = (1 - 0.63 * T / W) / 3 * W * T**3
    assert 0.2 / (1 / k2 - 1 / k1) == pytest.approx(G * J, rel=5e-3)


def test_default_mesh_is_converged():
    # The default mesh's k_rx within 0.15 % of a mesh 1.5x finer each way (the design compliance's mesh error, well
    # below the 20 % the study puts on it).
    cfg = SpokePlateMountConfig()
    fine = PlateOutOfPlaneStiffness(cfg, nx=60, ny=24)
    np.testing.assert_allclose(PlateOutOfPlaneStiffness(cfg), fine, rtol=1.5e-3)


def test_plate_design_compliance_is_the_fe_not_the_beam():
    # Without Poisson's ratio the plate is the beam model to 1 % (shear deformation, Φ ≈ 1 %, and the clamped ends'
    # warping); with steel's (0.296) the plate is stiffer, at most by 1/(1 - ν²) (bending held flat across), and
    # the design compliance is that stiffer plate's: a calibration given it does not know the plant's spring.
    cfg = SpokePlateMountConfig()
    no_poisson = dataclasses.replace(cfg, shear_modulus=cfg.youngs_modulus / 2)
    beam = lambda c: np.array(c.stiffness().rotational[:2])  # noqa: E731
    np.testing.assert_allclose(PlateOutOfPlaneStiffness(no_poisson)[1:], beam(no_poisson), rtol=1e-2)
    nu = cfg.youngs_modulus / (2 * cfg.shear_modulus) - 1
    ratio = (1 / cfg.design_compliance()) / beam(cfg)
    assert np.all(ratio > 1.02) and np.all(ratio < 1 / (1 - nu**2))


def test_cells_design_compliance_is_the_datasheet_not_the_plant_spring():
    # 1/(k_v Σ y²), 1/(k_v Σ x²) about the cells' centroid with k_v the datasheet's rated force over its deflection
    # at rated load: a plant whose cells are twice as stiff as their datasheet says leaves the design where the
    # datasheet puts it. Without a datasheet figure the design is the plant's cells' (the defaults are built from
    # the PSD-S1's 0.3 mm).
    cfg = LoadCellMountConfig(rated_deflection=PSD_S1_RATED_DEFLECTION)
    r = cfg.cell_positions_B() - cfg.cell_positions_B().mean(axis=0)
    k_v = cfg.rated_force / PSD_S1_RATED_DEFLECTION
    expected = 1 / (k_v * np.array([np.sum(r[:, 1] ** 2), np.sum(r[:, 0] ** 2)]))
    stiffer = dataclasses.replace(cfg, vertical_stiffness=2 * cfg.vertical_stiffness)
    np.testing.assert_allclose(stiffer.design_compliance(), expected, rtol=1e-12)
    np.testing.assert_allclose(1 / np.array(stiffer.stiffness().rotational[:2]), expected / 2, rtol=1e-12)
    np.testing.assert_allclose(LoadCellMountConfig().design_compliance(), expected, rtol=1e-12)


def test_bad_mesh_and_material_are_named():
    with pytest.raises(ConfigError, match="nx"):
        PlateOutOfPlaneStiffness(SpokePlateMountConfig(), nx=0)
    with pytest.raises(ConfigError, match="shear_modulus"):
        PlateOutOfPlaneStiffness(SpokePlateMountConfig(shear_modulus=30e9))
    with pytest.raises(ConfigError, match="rated_deflection"):
        LoadCellMountConfig(rated_deflection=0.0).validate()

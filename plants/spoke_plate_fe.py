"""The four-spoke plate's out-of-plane stiffness from a plate finite-element model: the designer's figure.

The plant's plate (``plants/mount_spoke_plate.py``) is four Euler-Bernoulli beams with Saint-Venant torsion. A
designer sizing the plate (Gattringer §3.2 sized theirs by FE) would compute its compliance at a finer level, and
that figure is what a calibration that does not know the answer may use. This module is that computation, from the
plate's geometry and material alone (never its ``stiffness()``):

- each spoke a Reissner-Mindlin plate of thickness t, meshed in ``nx`` x ``ny`` rectangular MITC4 elements
  (bilinear w, β_x, β_y; the transverse shear strains tied at the edge midpoints, which keeps a thin plate free
  of shear locking and of spurious modes; Bathe & Dvorkin 1985);
- plate bending, D = E t³ / (12 (1 − ν²)) with ν = E / (2G) − 1, so the spoke's width is held flat across
  (the beam model's E I is D (1 − ν²) w: the plate is stiffer by up to 1 / (1 − ν²), 9.6 % for steel, on a wide
  spoke); transverse shear κ G t with κ = 5/6;
- torsion from the same plate field, with the warping that the clamped ends restrain (the beam's G J / L, with
  J = β w t³, has free warping);
- the spoke's inner edge on the rigid hub (w = w₀ + θ_x y − θ_y x, β_x = −θ_y, β_y = θ_x), its outer edge clamped
  to the ring, the four spokes summed about the hub centre Co as in the beam model.

What it leaves out, like the beam model: the hub's and the ring's own bending, the fillets, the bolts.

Units: m, Pa, N/m, N·m/rad.

Examples:
    >>> from basesense.plants.mount_spoke_plate import SpokePlateMountConfig
    >>> from basesense.plants.spoke_plate_fe import PlateOutOfPlaneStiffness
    >>> k = PlateOutOfPlaneStiffness(SpokePlateMountConfig(), nx=12, ny=4)
    >>> k.shape  # (k_z [N/m], k_rx, k_ry [N·m/rad])
    (3,)
"""

import numpy as np
import scipy.linalg

from basesense.plants.validation import ConfigError

#: Spoke directions in B: +x, +y, -x, -y (spoke i = 1..4) [rad].
SPOKE_ANGLES = np.array([0.0, 0.5 * np.pi, np.pi, 1.5 * np.pi])

#: Transverse shear correction factor of a homogeneous plate [-].
SHEAR_CORRECTION = 5.0 / 6.0
#: The default mesh of one spoke (along, across): converged to 0.1 % (``tests/test_spoke_plate_fe.py``).
DEFAULT_MESH = (40, 16)

_GAUSS = np.array([-1.0, 1.0]) / np.sqrt(3.0)
_CORNERS = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])


def _shape(xi: float, eta: float) -> tuple[np.ndarray, np.ndarray]:
    """Bilinear shape functions at (ξ, η) and their (ξ, η) derivatives (2 x 4)."""
    N = 0.25 * (1 + _CORNERS[:, 0] * xi) * (1 + _CORNERS[:, 1] * eta)
    dN = 0.25 * np.array([_CORNERS[:, 0] * (1 + _CORNERS[:, 1] * eta), _CORNERS[:, 1] * (1 + _CORNERS[:, 0] * xi)])
    return N, dN


def _shear_strain_matrix(xi: float, eta: float, a: float, b: float) -> np.ndarray:
    """The shear strains (γ_x, γ_y) = (∂w/∂x − β_x, ∂w/∂y − β_y) at (ξ, η), 2 x 12, node DOFs (w, β_x, β_y)."""
    N, dN = _shape(xi, eta)
    B = np.zeros((2, 12))
    B[0, 0::3], B[0, 1::3] = dN[0] * 2 / a, -N
    B[1, 0::3], B[1, 2::3] = dN[1] * 2 / b, -N
    return B


def MitcElementStiffness(a: float, b: float, D: float, nu: float, shear: float) -> np.ndarray:
    """12 x 12 stiffness of a rectangular MITC4 plate element, sides ``a`` (x) by ``b`` (y) [m], bending
    rigidity ``D`` [N·m], Poisson's ratio ``nu`` [-], shear rigidity ``shear`` = κ G t [N/m]; node order (−,−),
    (+,−), (+,+), (−,+), DOFs (w [m], β_x, β_y [rad]) per node."""
    Db = D * np.array([[1.0, nu, 0.0], [nu, 1.0, 0.0], [0.0, 0.0, 0.5 * (1 - nu)]])
    # MITC4 on a rectangle: γ_x tied at the midpoints of the edges η = ±1, γ_y at ξ = ±1.
    gx = {s: _shear_strain_matrix(0.0, s, a, b)[0] for s in (-1.0, 1.0)}
    gy = {s: _shear_strain_matrix(s, 0.0, a, b)[1] for s in (-1.0, 1.0)}
    K = np.zeros((12, 12))
    jac = 0.25 * a * b
    for xi in _GAUSS:
        for eta in _GAUSS:
            _, dN = _shape(xi, eta)
            dx, dy = dN[0] * 2 / a, dN[1] * 2 / b
            Bb = np.zeros((3, 12))
            Bb[0, 1::3], Bb[1, 2::3] = dx, dy
            Bb[2, 1::3], Bb[2, 2::3] = dy, dx
            Bs = np.array(
                [
                    0.5 * (1 - eta) * gx[-1.0] + 0.5 * (1 + eta) * gx[1.0],
                    0.5 * (1 - xi) * gy[-1.0] + 0.5 * (1 + xi) * gy[1.0],
                ]
            )
            K += jac * (Bb.T @ Db @ Bb + shear * Bs.T @ Bs)
    return K


def SpokeHubStiffness(
    *,
    length: float,
    width: float,
    thickness: float,
    hub_radius: float,
    youngs_modulus: float,
    shear_modulus: float,
    nx: int,
    ny: int,
) -> np.ndarray:
    """3 x 3 stiffness of one spoke at the hub centre, in the spoke's axes (x' along it, out from the hub), order
    (w₀ [m], θ_x', θ_y' [rad]), conjugate to (f_z [N], M_x', M_y' [N·m]); the spoke x' ∈ [R, R + L],
    y' ∈ [−w/2, w/2], its inner edge on the rigid hub, its outer edge clamped."""
    E, G, t = youngs_modulus, shear_modulus, thickness
    nu = E / (2.0 * G) - 1.0
    if not -1.0 < nu < 0.5:
        raise ConfigError(f"mount.shear_modulus: E / (2 G) - 1 = {nu:.3f} is no Poisson's ratio of a solid")
    D = E * t**3 / (12.0 * (1.0 - nu**2))
    a, b = length / nx, width / ny
    Ke = MitcElementStiffness(a, b, D, nu, SHEAR_CORRECTION * G * t)
    node = lambda i, j: i * (ny + 1) + j  # noqa: E731
    n = 3 * (nx + 1) * (ny + 1)
    K = np.zeros((n, n))
    for i in range(nx):
        for j in range(ny):
            nodes = [node(i, j), node(i + 1, j), node(i + 1, j + 1), node(i, j + 1)]
            dofs = np.array([3 * m + k for m in nodes for k in range(3)])
            K[np.ix_(dofs, dofs)] += Ke
    hub = np.array([3 * node(0, j) + k for j in range(ny + 1) for k in range(3)])
    clamped = {3 * node(nx, j) + k for j in range(ny + 1) for k in range(3)}
    free = np.array([d for d in range(n) if d not in clamped and d not in set(hub)])
    # The hub's edge follows the rigid hub's (w₀, θ_x', θ_y'): w = w₀ + θ_x' y − θ_y' x, β_x = −θ_y', β_y = θ_x'.
    T = np.zeros((hub.size, 3))
    for j in range(ny + 1):
        y = -0.5 * width + j * b
        T[3 * j] = [1.0, y, -hub_radius]
        T[3 * j + 1] = [0.0, 0.0, -1.0]
        T[3 * j + 2] = [0.0, 1.0, 0.0]
    Khh, Khf, Kff = K[np.ix_(hub, hub)], K[np.ix_(hub, free)], K[np.ix_(free, free)]
    condensed = Khh - Khf @ scipy.linalg.solve(Kff, Khf.T, assume_a="pos")
    return T.T @ condensed @ T


def PlateOutOfPlaneStiffness(config, *, nx: int | None = None, ny: int | None = None) -> np.ndarray:
    """(k_z [N/m], k_rx [N·m/rad], k_ry [N·m/rad]) of the hub at Co from the plate FE model of the four spokes
    (``nx`` x ``ny`` elements a spoke; ``DEFAULT_MESH`` if not given), from the geometry and material of ``config``
    (a ``SpokePlateMountConfig``; not its beam ``stiffness()``).

    Raises:
        ConfigError: a bad config field or mesh (named).
    """
    config.validate()
    nx, ny = (DEFAULT_MESH[0] if nx is None else nx), (DEFAULT_MESH[1] if ny is None else ny)
    for name, v in (("nx", nx), ("ny", ny)):
        if not (isinstance(v, int | np.integer) and v >= 1):
            raise ConfigError(f"{name}: {v!r} elements; a mesh needs a positive integer")
    K_loc = SpokeHubStiffness(
        length=config.spoke_length,
        width=config.spoke_width,
        thickness=config.thickness,
        hub_radius=config.hub_radius,
        youngs_modulus=config.youngs_modulus,
        shear_modulus=config.shear_modulus,
        nx=nx,
        ny=ny,
    )
    K = np.zeros((3, 3))
    for angle in SPOKE_ANGLES:
        c, s = np.cos(angle), np.sin(angle)
        # (w₀, θ_x', θ_y') of the spoke from (w₀, θ_x, θ_y) at Co in B: θ' = Rᵀ θ.
        R = np.array([[1.0, 0.0, 0.0], [0.0, c, s], [0.0, -s, c]])
        K += R.T @ K_loc @ R
    return np.diag(K).copy()

"""The tool-change contact: a clamping unit (bore with a radius chamfer or a conical opening) and a tool.

Gattringer et al. 2021 §7 (Fig. 13): a cylindrical tool shank slides down the clamp's
rounded opening into its bore, where the holder dictates the horizontal position. Here:

- the holder is a rigid body of revolution about its z axis, drawn as a surface mesh (OBJ,
  cached per geometry): a blind bore of radius r_tool + clearance and ``bore_depth`` (its
  bottom is the tool's seat), opening through a quarter-circle ``chamfer_radius`` fillet
  (``opening: radius``) or a 45° cone of the same height (``opening: cone``, the paper's
  suggested improvement), in a cylinder of ``outer_radius``;
- the tool is a solid cylinder of ``tool_radius``, ``tool_length``, ``tool_mass``, its frame at
  the shank's centre. It touches at two heights: its bottom rim, and the height of the bore's
  mouth when seated (a shank in a bore bears at its rim and, tilted, on the opposite side higher up).

Two contact representations (``contact``), both checked by ``tests/test_toolholder.py`` (a side
push balanced at the wall, at any angle round the axis; a push on the opening answered along the
45° normal; a tool dropped in seats and carries its weight; a tilted tool seats below the jam angle
of the geometry and wedges above it):

- ``point`` (default): Drake point contact between spheres and boxes, whose normals are right. The
  holder is convex boxes (``HolderBoxes``: per sector of ``segments``, the bore wall, the opening's
  facets and the top; a three-pad seat), the tool's two rims are rings of ``rim_spheres`` spheres of
  ``rim_radius`` (``RimSpheres``). The polygons add play: between ``clearance`` and
  ``ClearanceRange(config)[1]`` (35 µm more at the defaults), depending on the direction round the
  axis. About 0.3 ms per 400 µs step with the tool in the bore (the queries of ~250 sphere-box
  pairs), against 3-13 ms for the hydroelastic model; a holder of 64 convex sector pieces instead of
  boxes registered faster but queried 3-4x slower (GJK), so boxes.
- ``hydroelastic``: the holder a rigid surface mesh, the tool's two bands of ``band_length`` compliant
  (``hydroelastic_modulus``: at 1e10 Pa a 50 N side load sinks the tool ~10 µm into the wall). The
  holder mesh under point contact would be its convex hull, without a bore.

Friction μ and clearance are parameters. ``ContactWrenchOnTool`` sums the contact results (point
pairs or hydroelastic patches) into the wrench the holder exerts on the tool (the ground truth the
insertion is scored on).

Examples:
    >>> from basesense.plants.toolholder import ToolholderConfig, HolderMeshPath
    >>> cfg = ToolholderConfig(clearance=1e-4)
    >>> HolderMeshPath(cfg).endswith(".obj")
    True
"""

import hashlib
import json
import os
import tempfile
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import (
    AddCompliantHydroelasticProperties,
    AddContactMaterial,
    AddRigidHydroelasticProperties,
    Box,
    Cylinder,
    Mesh,
    ProximityProperties,
    Sphere,
)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ContactResults, CoulombFriction, MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex, RigidBody, SpatialInertia
from pydrake.systems.framework import Context, LeafSystem

from basesense.plants.validation import ConfigError, check_choice, check_scalar


@dataclass
class ToolholderConfig:
    """Geometry and contact parameters of the tool and its holder.

    Attributes:
        tool_radius: Shank radius [m].
        tool_length: Shank length [m].
        tool_mass: Tool mass [kg] (2-5 kg).
        clearance: Bore radius minus tool radius [m].
        opening: ``radius`` (quarter-circle fillet, the paper's clamp) or ``cone`` (45°).
        chamfer_radius: Fillet radius, or the cone's height and width [m].
        bore_depth: Depth of the bore below the holder's top [m]; its bottom is the seat.
        outer_radius: Holder's outer radius [m].
        friction: Coulomb friction coefficient μ (static = dynamic).
        hydroelastic_modulus: Tool's hydroelastic modulus [Pa].
        dissipation: Hunt-Crossley dissipation [s/m] (SAP ignores it: the hydroelastic model's contacts
            keep Drake's default dissipation time scale).
        resolution_hint: Tool's hydroelastic mesh size [m] (its polygon lies inside the true
            cylinder by about r(1 - cos(h/2r)): 2 mm gives ~25 µm on a 20 mm shank).
        band_length: Length of each of the tool's two contact bands [m] (below).
        seat_width: Radial width of the seat ring the tool's face stands on [m] (a shoulder, as a
            tool holder's face seat; a full-face seat would cost SAP ~3x the constraints).
        segments: Facets around the axis of the holder (mesh facets, or the point model's boxes per ring).
        opening_segments: Facets along the fillet (or cone) profile.
        contact: ``point`` (default: the holder as convex boxes, the tool's rims as rings of spheres) or
            ``hydroelastic`` (the holder as a rigid mesh, the tool's bands compliant); module docstring.
        rim_radius: Point model: radius of the spheres that make the tool's rims [m]: the rim's round, which
            widens the opening's capture range by about itself (0.25 mm: nearly the hydroelastic bands'
            sharp edge; a 1 mm round let a 2.4 mm misalignment in).
        rim_spheres: Point model: spheres per rim ring.
        point_stiffness: Point model: contact stiffness per sphere [N/m] (holder and tool each get twice it;
            Drake combines them in series).
        relaxation_time: Point model: SAP's dissipation time scale of a contact [s] (damping = τ k; each
            geometry gets half, Drake sums them). Without it Drake's default (0.1 s per geometry) puts SAP's
            contacts in their near-rigid regime, whose compliance then ignores ``point_stiffness``.
    """

    tool_radius: float = 0.02
    tool_length: float = 0.1
    tool_mass: float = 3.0
    clearance: float = 1e-4
    opening: str = "radius"
    chamfer_radius: float = 0.002
    bore_depth: float = 0.05
    outer_radius: float = 0.04
    friction: float = 0.2
    hydroelastic_modulus: float = 1e10
    dissipation: float = 5.0
    resolution_hint: float = 0.002
    band_length: float = 0.01
    seat_width: float = 0.003
    segments: int = 64
    opening_segments: int = 8
    contact: str = "point"
    rim_radius: float = 2.5e-4
    rim_spheres: int = 96
    point_stiffness: float = 1e7
    relaxation_time: float = 1e-3

    def validate(self) -> None:
        """Raises ConfigError naming the first bad field."""
        for name in (
            "tool_radius",
            "tool_length",
            "tool_mass",
            "clearance",
            "chamfer_radius",
            "bore_depth",
            "outer_radius",
            "hydroelastic_modulus",
            "resolution_hint",
            "band_length",
            "seat_width",
        ):
            check_scalar(f"toolholder.{name}", getattr(self, name), positive=True)
        check_scalar("toolholder.friction", self.friction, nonnegative=True)
        check_scalar("toolholder.dissipation", self.dissipation, nonnegative=True)
        check_choice("toolholder.opening", self.opening, ("radius", "cone"))
        check_choice("toolholder.contact", self.contact, ("point", "hydroelastic"))
        check_scalar("toolholder.rim_radius", self.rim_radius, positive=True)
        check_scalar("toolholder.point_stiffness", self.point_stiffness, positive=True)
        check_scalar("toolholder.relaxation_time", self.relaxation_time, positive=True)
        if 2 * self.rim_radius > min(self.band_length, self.tool_radius):
            raise ConfigError("toolholder.rim_radius: a rim sphere must fit in a band and in the tool's radius")
        for name in ("segments", "opening_segments", "rim_spheres"):
            if not (isinstance(getattr(self, name), int) and getattr(self, name) >= 4):
                raise ConfigError(f"toolholder.{name}: {getattr(self, name)!r} is not an integer >= 4")
        if self.outer_radius <= self.tool_radius + self.clearance + self.chamfer_radius:
            raise ConfigError("toolholder.outer_radius: must exceed tool_radius + clearance + chamfer_radius")
        if not 2 * self.band_length <= min(self.tool_length, self.bore_depth - self.chamfer_radius):
            raise ConfigError("toolholder.band_length: two bands must fit on the tool and in the bore")
        if self.seat_width >= self.bore_radius():
            raise ConfigError("toolholder.seat_width: must be smaller than the bore's radius")
        if self.bore_depth <= self.chamfer_radius:
            raise ConfigError("toolholder.bore_depth: must exceed chamfer_radius")

    def bore_radius(self) -> float:
        """r_tool + clearance [m]."""
        return self.tool_radius + self.clearance


def HolderProfile(config: ToolholderConfig) -> list[tuple[float, float]]:
    """(r, z) [m] of the holder's surface of revolution, from the seat's centre outward and round.

    The holder's top is z = 0; the seat is the ring of ``seat_width`` at z = -bore_depth round the
    bore's bottom edge, with a 1 mm recess inside it.
    """
    rb, rc, d, w = config.bore_radius(), config.chamfer_radius, config.bore_depth, config.seat_width
    recess = 1e-3  # below the seat ring: the tool's face bears on the ring only
    profile = [(0.0, -d - recess), (rb - w, -d - recess), (rb - w, -d), (rb, -d), (rb, -rc)]
    for a in np.linspace(0.0, np.pi / 2, config.opening_segments + 1)[1:]:
        if config.opening == "radius":  # fillet centred at (rb + rc, -rc)
            profile.append((rb + rc - rc * np.cos(a), -rc + rc * np.sin(a)))
        else:
            s = a / (np.pi / 2)
            profile.append((rb + rc * s, -rc + rc * s))
    base = 0.2 * d + recess
    profile += [(config.outer_radius, 0.0), (config.outer_radius, -d - base), (0.0, -d - base)]
    return profile


def HolderMeshPath(config: ToolholderConfig) -> str:
    """Writes (once per geometry) the holder's closed surface mesh as OBJ; returns its path."""
    config.validate()
    geometry = {
        k: v
        for k, v in asdict(config).items()
        if k
        in (
            "tool_radius",
            "clearance",
            "opening",
            "chamfer_radius",
            "bore_depth",
            "outer_radius",
            "segments",
            "opening_segments",
            "seat_width",
        )
    }
    geometry["profile_version"] = 2  # the seat ring
    key = hashlib.sha1(json.dumps(geometry, sort_keys=True).encode()).hexdigest()[:16]
    path = Path(tempfile.gettempdir()) / "basesense_meshes" / f"holder_{key}.obj"
    if path.exists():
        return str(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    profile = HolderProfile(config)
    n = config.segments
    th = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    lines = []
    # Axis points once each (profile ends), rings elsewhere; faces wound so normals point out of the solid.
    index = []
    count = 0
    for r, z in profile:
        if r == 0.0:
            lines.append(f"v 0 0 {z:.9f}")
            index.append([count] * n)
            count += 1
        else:
            ring = []
            for t in th:
                lines.append(f"v {r * np.cos(t):.9f} {r * np.sin(t):.9f} {z:.9f}")
                ring.append(count)
                count += 1
            index.append(ring)
    for i in range(len(profile) - 1):
        a_ring, b_ring = index[i], index[i + 1]
        for j in range(n):
            a, b = a_ring[j], a_ring[(j + 1) % n]
            c, d = b_ring[j], b_ring[(j + 1) % n]
            for tri in ((a, c, b), (b, c, d)):
                if len(set(tri)) == 3:
                    lines.append("f " + " ".join(str(k + 1) for k in tri))
    tmp = path.with_suffix(f".{os.getpid()}.tmp")  # one a process: parallel builders never share it
    tmp.write_text("\n".join(lines) + "\n")
    tmp.replace(path)
    return str(path)


def AddToolholder(
    plant: MultibodyPlant, config: ToolholderConfig, X_WH: RigidTransform, *, body: RigidBody | None = None
) -> list:
    """Registers the holder on ``body`` (default: the world) at X_WH, as ``config.contact`` says: a rigid
    hydroelastic mesh, or the point model's convex boxes (``HolderBoxes``). Returns the collision geometry ids."""
    body = plant.world_body() if body is None else body
    props = ProximityProperties()
    mesh = Mesh(HolderMeshPath(config))
    if plant.geometry_source_is_registered():
        plant.RegisterVisualGeometry(body, X_WH, mesh, "toolholder_visual", np.array([0.6, 0.6, 0.65, 1.0]))
    if config.contact == "hydroelastic":
        AddRigidHydroelasticProperties(props)
        AddContactMaterial(
            dissipation=config.dissipation, friction=CoulombFriction(config.friction, config.friction), properties=props
        )
        return [plant.RegisterCollisionGeometry(body, X_WH, mesh, "toolholder", props)]
    _PointMaterial(config, props)
    return [
        plant.RegisterCollisionGeometry(body, X_WH @ X_HB, box, f"toolholder_{i}", props)
        for i, (box, X_HB) in enumerate(HolderBoxes(config))
    ]


def _PointMaterial(config: ToolholderConfig, props: ProximityProperties) -> None:
    """The point model's contact material on one side of the pair (half the pair's compliance and time scale)."""
    AddContactMaterial(
        dissipation=config.dissipation,
        point_stiffness=2 * config.point_stiffness,
        friction=CoulombFriction(config.friction, config.friction),
        properties=props,
    )
    props.AddProperty("material", "relaxation_time", config.relaxation_time / 2)


#: Thickness of the point model's boxes behind the holder's surface [m].
_BOX_THICKNESS = 1e-3


def HolderBoxes(config: ToolholderConfig) -> list[tuple[Box, RigidTransform]]:
    """The point model of the holder: convex boxes (Box, X_HB in the holder frame H) whose faces are the holder's.

    Per sector of ``segments`` round the axis, one box per facet of the profile above the seat: the bore wall
    (its face tangent to the bore at the sector's middle: a circumscribed polygon, so the clearance is never
    smaller than ``clearance`` and at most ``bore_radius() (1/cos(π/segments) - 1)`` larger between faces), the
    opening's facets (one for the cone) and the top. Each box ends exactly at its facet's ends along the
    profile (the fillet is convex in profile: a longer box would stand proud of the next facet) and overlaps
    its neighbours round the axis (the bore is concave there: the overlap stays behind the faces). The seat is
    three pads at 120° on the seat's ring: a kinematic seat (a full face would put every rim sphere in contact,
    one SAP constraint each).
    """
    profile = HolderProfile(config)
    rb, rc, d, t, n = config.bore_radius(), config.chamfer_radius, config.bore_depth, _BOX_THICKNESS, config.segments
    start = profile.index((rb, -rc))
    opening = profile[start : start + config.opening_segments + 1]
    if config.opening == "cone":
        opening = [opening[0], opening[-1]]
    facets = [((rb, -d), (rb, -rc))] + list(zip(opening[:-1], opening[1:], strict=True))
    facets.append(((rb + rc, 0.0), (config.outer_radius, 0.0)))
    boxes = []
    for (r0, z0), (r1, z1) in facets:
        length = float(np.hypot(r1 - r0, z1 - z0))
        u = np.array([r1 - r0, z1 - z0]) / length
        e1, e3 = np.array([u[0], 0.0, u[1]]), np.array([-u[1], 0.0, u[0]])  # along the facet; into the free space
        R_SB = RotationMatrix(np.column_stack([e1, [0.0, 1.0, 0.0], e3]))
        p_SBo = np.array([(r0 + r1) / 2, 0.0, (z0 + z1) / 2]) - e3 * t / 2
        width = 2.2 * (max(r0, r1) + t) * np.tan(np.pi / n)
        for theta in 2 * np.pi * np.arange(n) / n:
            X_HS = RigidTransform(RotationMatrix.MakeZRotation(theta), np.zeros(3))
            boxes.append((Box(length, width, t), X_HS @ RigidTransform(R_SB, p_SBo)))
    pad = min(config.seat_width, 2e-3)
    for theta in np.radians([90.0, 210.0, 330.0]):
        X_HS = RigidTransform(RotationMatrix.MakeZRotation(theta), np.zeros(3))
        boxes.append(
            (Box(config.seat_width, pad, t), X_HS @ RigidTransform([rb - config.seat_width / 2, 0.0, -d - t / 2]))
        )
    return boxes


def AddTool(plant: MultibodyPlant, config: ToolholderConfig, instance: ModelInstanceIndex | None = None) -> RigidBody:
    """Adds the tool body (its frame at the shank's centre, axis z) with its contact geometry: two compliant
    hydroelastic bands, or the point model's two rings of rim spheres (``RimSpheres``)."""
    args = ("tool_shank",) if instance is None else ("tool_shank", instance)
    tool = plant.AddRigidBody(
        *args, SpatialInertia.SolidCylinderWithMass(config.tool_mass, config.tool_radius, config.tool_length, [0, 0, 1])
    )
    props = ProximityProperties()
    friction = CoulombFriction(config.friction, config.friction)
    if config.contact == "hydroelastic":
        AddCompliantHydroelasticProperties(config.resolution_hint, config.hydroelastic_modulus, props)
        AddContactMaterial(dissipation=config.dissipation, friction=friction, properties=props)
        band = Cylinder(config.tool_radius, config.band_length)
        for name, z in zip(("tool_band_bottom", "tool_band_mouth"), ToolBandCentres(config), strict=True):
            plant.RegisterCollisionGeometry(tool, RigidTransform([0.0, 0.0, z]), band, name, props)
    else:
        _PointMaterial(config, props)
        sphere = Sphere(config.rim_radius)
        for i, p_TS in enumerate(RimSpheres(config)):
            plant.RegisterCollisionGeometry(tool, RigidTransform(p_TS), sphere, f"tool_rim_{i}", props)
    if plant.geometry_source_is_registered():
        plant.RegisterVisualGeometry(
            tool,
            RigidTransform(),
            Cylinder(config.tool_radius, config.tool_length),
            "tool_shank_visual",
            np.array([0.8, 0.5, 0.2, 1.0]),
        )
    return tool


def RimSpheres(config: ToolholderConfig) -> np.ndarray:
    """Centres (N x 3, tool frame) [m] of the point model's rim spheres: ``rim_spheres`` per ring, the rings at
    the bottom rim (the spheres' lowest points on the tool's bottom face) and at the mouth band's centre; each
    sphere's outermost point on the shank's radius. Between two spheres the ring's envelope dips inward by
    ``(tool_radius - rim_radius)(1 - cos(π/rim_spheres))``."""
    rho, n = config.rim_radius, config.rim_spheres
    phi = 2 * np.pi * np.arange(n) / n
    ring = (config.tool_radius - rho) * np.column_stack([np.cos(phi), np.sin(phi)])
    centres = []
    for z in (-config.tool_length / 2 + rho, ToolBandCentres(config)[1]):
        centres.append(np.column_stack([ring, np.full(n, z)]))
    return np.vstack(centres)


def ClearanceRange(config: ToolholderConfig) -> tuple[float, float]:
    """(least, largest) radial play [m] of the tool's rim in the bore as modelled: exactly ``clearance`` for
    hydroelastic bands less their polygon's inset (``resolution_hint``); for the point model, ``clearance`` plus
    up to the bore polygon's and the rim ring's scallops (a push at any angle round the axis)."""
    if config.contact == "hydroelastic":
        inset = config.tool_radius * (1 - np.cos(config.resolution_hint / (2 * config.tool_radius)))
        return config.clearance, config.clearance + 2 * inset
    bore = config.bore_radius() * (1 / np.cos(np.pi / config.segments) - 1)
    rim = (config.tool_radius - config.rim_radius) * (1 - np.cos(np.pi / config.rim_spheres))
    return config.clearance, config.clearance + bore + rim


def ToolBandCentres(config: ToolholderConfig) -> tuple[float, float]:
    """z of the two contact bands in the tool frame [m]: the bottom rim, and the bore's mouth when seated."""
    bottom = -config.tool_length / 2
    mouth = min(config.bore_depth - config.chamfer_radius, config.tool_length) - config.band_length / 2
    return bottom + config.band_length / 2, bottom + mouth


def _wrench_on(results, tool_geometries: set, p_WQ: np.ndarray) -> SpatialForce:
    """Sum of the contact forces (point pairs and hydroelastic patches) on the geometries ``tool_geometries``,
    at point Q, in W."""
    tau, force = np.zeros(3), np.zeros(3)
    for i in range(results.num_point_pair_contacts()):
        info = results.point_pair_contact_info(i)
        pair = info.point_pair()
        # contact_force() acts on body B at contact_point().
        if pair.id_B in tool_geometries:
            f = info.contact_force()
        elif pair.id_A in tool_geometries:
            f = -info.contact_force()
        else:
            continue
        force += f
        tau += np.cross(info.contact_point() - p_WQ, f)
    total = SpatialForce(tau, force)
    for i in range(results.num_hydroelastic_contacts()):
        info = results.hydroelastic_contact_info(i)
        surface = info.contact_surface()
        # F_Ac_W acts on the body of geometry M, at the surface centroid C.
        if surface.id_M() in tool_geometries:
            F_C = info.F_Ac_W()
        elif surface.id_N() in tool_geometries:
            F_C = -info.F_Ac_W()
        else:
            continue
        total = total + F_C.Shift(p_WQ - surface.centroid())
    return total


def ToolGeometries(plant: MultibodyPlant, tool: RigidBody) -> set:
    """Collision geometry ids of the tool body."""
    return set(plant.GetCollisionGeometriesForBody(tool))


def ContactWrenchOnTool(
    plant: MultibodyPlant, plant_context: Context, tool: RigidBody, *, p_ToQ: Sequence[float] = (0.0, 0.0, 0.0)
) -> SpatialForce:
    """The holder's wrench on the tool at point Q (p_ToQ in the tool frame; default its origin), in W."""
    results = plant.get_contact_results_output_port().Eval(plant_context)
    X_WT = tool.EvalPoseInWorld(plant_context)
    return _wrench_on(results, ToolGeometries(plant, tool), X_WT @ np.asarray(p_ToQ, float))


class ToolContactWrench(LeafSystem):
    """The holder's wrench on the tool at a point Q fixed on it, in W: ground truth of the insertion.

    Input ports:
        contact_results: The plant's ContactResults (abstract).
        body_poses: The plant's body poses (abstract list of RigidTransform).

    Output ports:
        contact_wrench: F_Q_W [τ (N·m); f (N)] (6).

    Examples:
        >>> # wired by diagrams/scenarios/insertion.py from the station's exported ports
    """

    def __init__(self, plant, tool, p_ToQ=(0.0, 0.0, 0.0)):
        super().__init__()
        self._ids = ToolGeometries(plant, tool)
        self._index = int(tool.index())
        self._p_ToQ = np.asarray(p_ToQ, float)
        self._results = self.DeclareAbstractInputPort("contact_results", AbstractValue.Make(ContactResults()))
        self._poses = self.DeclareAbstractInputPort("body_poses", AbstractValue.Make([RigidTransform()]))
        self.DeclareVectorOutputPort("contact_wrench", 6, self._calc)

    def _calc(self, context, output) -> None:
        X_WT = self._poses.Eval(context)[self._index]
        F = _wrench_on(self._results.Eval(context), self._ids, X_WT @ self._p_ToQ)
        output.SetFromVector(F.get_coeffs())

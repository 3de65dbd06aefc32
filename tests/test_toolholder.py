"""Evidence for the contact representation of the tool change.

Both models (``contact: point``, the default: the holder as convex boxes and the tool's rims as rings of
spheres; ``hydroelastic``: a rigid holder mesh and compliant bands) must give forces of the right direction
and size on known configurations: a tool pushed sideways into the bore wall balances the push at the wall
(at the clearance the model's polygons allow), pushed down onto the opening it is pushed towards the axis
along the surface normal there, dropped in it seats and carries its weight, and tilted beyond the angle the
geometry allows it wedges above the seat.
"""

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import AddMultibodyPlant, ExternallyAppliedSpatialForce, MultibodyPlantConfig
from pydrake.multibody.tree import FixedOffsetFrame, PrismaticJoint, SpatialInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantValueSource

from basesense.plants.toolholder import (
    AddTool,
    AddToolholder,
    ClearanceRange,
    ContactWrenchOnTool,
    HolderProfile,
    RimSpheres,
    ToolBandCentres,
    ToolholderConfig,
)
from basesense.plants.validation import ConfigError


def _world(config, force_W, rail_x=None, contact_model="hydroelastic", p_ToQ=(0.0, 0.0, 0.0)):
    b = DiagramBuilder()
    plant, _ = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=4e-4, discrete_contact_approximation="sap", contact_model=contact_model), b
    )
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, 0.0])
    AddToolholder(plant, config, RigidTransform())
    tool = AddTool(plant, config)
    joint = None
    if rail_x is not None:
        rail = plant.AddFrame(FixedOffsetFrame("rail", plant.world_frame(), RigidTransform([rail_x, 0.0, 0.0])))
        joint = plant.AddJoint(PrismaticJoint("rail_z", rail, tool.body_frame(), [0.0, 0.0, 1.0]))
    plant.Finalize()
    f = ExternallyAppliedSpatialForce()
    f.body_index, f.p_BoBq_B, f.F_Bq_W = tool.index(), np.asarray(p_ToQ), SpatialForce(np.zeros(3), np.asarray(force_W))
    src = b.AddSystem(ConstantValueSource(AbstractValue.Make([f])))
    b.Connect(src.get_output_port(), plant.get_applied_spatial_force_input_port())
    diagram = b.Build()
    sim = Simulator(diagram)
    return sim, plant, tool, joint


@pytest.mark.parametrize("contact, angle_deg", [("point", 0.0), ("point", 1.4), ("hydroelastic", 0.0)])
def test_side_push_into_the_bore_wall_is_resisted_horizontally_by_the_load(contact, angle_deg):
    # 1.4°: between two of the point model's wall boxes (5.6° apart) and two rim spheres (3.75°).
    cfg = ToolholderConfig(friction=0.0, contact=contact)
    u = np.array([np.cos(np.radians(angle_deg)), np.sin(np.radians(angle_deg)), 0.0])
    # Pushed midway between its two bands, so that it translates without tilting.
    sim, plant, tool, _ = _world(
        cfg, 50.0 * u, contact_model=contact, p_ToQ=(0.0, 0.0, float(np.mean(ToolBandCentres(cfg))))
    )
    ctx = plant.GetMyMutableContextFromRoot(sim.get_mutable_context())
    z = -cfg.bore_depth + cfg.tool_length / 2 + 1e-3  # 1 mm above the seat, inside the bore
    plant.SetFreeBodyPose(ctx, tool, RigidTransform([0.0, 0.0, z]))
    sim.AdvanceTo(0.3)
    F = ContactWrenchOnTool(plant, ctx, tool)
    # At rest the wall carries the push (1 % for what is left of the motion after 0.3 s).
    np.testing.assert_allclose(F.translational(), -50.0 * u, atol=0.5)
    travel = tool.EvalPoseInWorld(ctx).translation() @ u
    # At the wall: within the play the model's polygons allow, plus its sinking into the wall (the point
    # model's spheres have ``point_stiffness`` each and at least one per band bears; the hydroelastic
    # tool sinks < 10 µm at 1e10 Pa).
    least, largest = ClearanceRange(cfg)
    sink = 50.0 / cfg.point_stiffness if contact == "point" else 1e-5
    assert least <= travel < largest + sink


@pytest.mark.parametrize("contact", ["point", "hydroelastic"])
@pytest.mark.parametrize("opening", ["radius", "cone"])
def test_pressing_down_on_the_opening_pushes_the_tool_towards_the_axis_along_the_normal(opening, contact):
    # The tool on a vertical rail at the lateral offset where its rim meets the opening's 45° point.
    cfg = ToolholderConfig(friction=0.0, opening=opening, contact=contact)
    rb, rc = cfg.bore_radius(), cfg.chamfer_radius
    r45 = rb + rc - rc * np.cos(np.pi / 4) if opening == "radius" else rb + rc / 2
    z45 = -rc + rc * np.sin(np.pi / 4) if opening == "radius" else -rc / 2
    # The point model's rim is rounded (spheres of rim_radius): its 45° point lies rim_radius (1 - 1/√2)
    # inside the shank's radius and above its bottom.
    inset = cfg.rim_radius * (1 - np.sqrt(0.5)) if contact == "point" else 0.0
    offset = r45 - cfg.tool_radius + inset
    z45 -= inset
    sim, plant, tool, joint = _world(cfg, [0.0, 0.0, -50.0], rail_x=offset, contact_model=contact)
    ctx = plant.GetMyMutableContextFromRoot(sim.get_mutable_context())
    joint.set_translation(ctx, z45 + cfg.tool_length / 2 + 5e-5)
    sim.AdvanceTo(0.4)
    f = ContactWrenchOnTool(plant, ctx, tool).translational()
    assert f[2] == pytest.approx(50.0, rel=1e-3)  # carries the load
    assert f[0] < 0 and abs(f[1]) < 0.5  # towards the axis
    # The 45° normal, to within the opening's facet angle.
    facet = (np.pi / 2) / cfg.opening_segments
    assert np.tan(np.pi / 4 - facet) <= -f[0] / f[2] <= np.tan(np.pi / 4 + facet)


def test_point_contact_on_the_holder_mesh_does_not_see_the_bore():
    # Why the point model is built of boxes: point contact uses a mesh's convex hull, a solid without a bore.
    cfg = ToolholderConfig(friction=0.0, contact="hydroelastic")
    sim, plant, tool, _ = _world(cfg, [50.0, 0.0, 0.0], contact_model="point")
    ctx = plant.GetMyMutableContextFromRoot(sim.get_mutable_context())
    plant.SetFreeBodyPose(ctx, tool, RigidTransform([0.0, 0.0, -cfg.bore_depth + cfg.tool_length / 2 + 1e-3]))
    sim.AdvanceTo(0.1)
    assert abs(tool.EvalPoseInWorld(ctx).translation()[0]) > 10 * cfg.clearance  # nothing held it


def test_profile_and_bad_geometry():
    cfg = ToolholderConfig()
    r = np.array([p[0] for p in HolderProfile(cfg)])
    assert np.isclose(r[3], cfg.tool_radius + cfg.clearance) and r.max() == cfg.outer_radius
    assert np.isclose(r[3] - r[1], cfg.seat_width)  # the seat ring round the bore's bottom edge
    with pytest.raises(ConfigError, match="toolholder.clearance"):
        ToolholderConfig(clearance=-1e-4).validate()
    with pytest.raises(ConfigError, match="toolholder.opening"):
        ToolholderConfig(opening="square").validate()


def test_a_tool_dropped_in_seats_and_carries_its_weight():
    cfg = ToolholderConfig(friction=0.2)
    b = DiagramBuilder()
    plant, _ = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=4e-4, discrete_contact_approximation="sap", contact_model="point"), b
    )
    AddToolholder(plant, cfg, RigidTransform())
    tool = AddTool(plant, cfg)
    plant.Finalize()
    sim = Simulator(b.Build())
    ctx = plant.GetMyMutableContextFromRoot(sim.get_mutable_context())
    seated = -cfg.bore_depth + cfg.tool_length / 2
    plant.SetFreeBodyPose(ctx, tool, RigidTransform([3e-5, -2e-5, seated + 2e-3]))  # 2 mm above the seat
    sim.AdvanceTo(0.5)
    X = tool.EvalPoseInWorld(ctx)
    F = ContactWrenchOnTool(plant, ctx, tool)
    weight = cfg.tool_mass * 9.81
    # At rest on the seat: the seat carries the weight (0.5 % for the remaining bounce), nothing lateral.
    np.testing.assert_allclose(F.translational(), [0.0, 0.0, weight], atol=0.005 * weight)
    # Its bottom on the seat, sunk by the weight over three pads' spheres at most (each point_stiffness).
    assert -weight / cfg.point_stiffness <= X.translation()[2] - seated <= 1e-6
    assert np.hypot(*X.translation()[:2]) <= ClearanceRange(cfg)[1]  # inside the bore
    assert abs(RollPitchYaw(X.rotation()).vector()).max() < 1e-3  # upright


def JamAngle(cfg) -> float:
    """The tilt [rad] above which the point model's two rim rings cannot both enter the bore: their
    horizontal span l sin θ + 2 ((r - ρ) cos θ + ρ) reaches the bore's diameter (l: the rings' separation)."""
    z = RimSpheres(cfg)[:, 2]
    sep = z.max() - z.min()
    R, rho, rb = cfg.tool_radius - cfg.rim_radius, cfg.rim_radius, cfg.bore_radius()
    lo, hi = 0.0, 0.2
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if sep * np.sin(mid) + 2 * (R * np.cos(mid) + rho) < 2 * rb else (lo, mid)
    return lo


@pytest.mark.parametrize("factor", [0.8, 1.25])
def test_a_tilted_tool_wedges_at_the_angle_the_geometry_predicts(factor):
    # The tool held at a fixed tilt about x, free to slide along y and z, pushed down by 50 N, friction 0.2
    # (the insertion's). Below the jam angle it slides in and seats; above it the two rims bear on opposite
    # sides of the bore and it wedges with its mouth-band ring on the opening, above the seat (frictionless,
    # the wedge's near-vertical bearing at the bottom of the fillet would squeeze it in through the contact
    # compliance: a steel tool with friction does not). Seen: it still seats at 1.1x the angle, wedges from
    # 1.25x: the contacts' give under the wedge's forces (~10 µm a side at 1e7 N/m) is 10 % of the span.
    cfg = ToolholderConfig(friction=0.2)
    theta = factor * JamAngle(cfg)
    b = DiagramBuilder()
    plant, _ = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=4e-4, discrete_contact_approximation="sap", contact_model="point"), b
    )
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, 0.0])
    AddToolholder(plant, cfg, RigidTransform())
    tool = AddTool(plant, cfg)
    carriage = plant.AddRigidBody("carriage", SpatialInertia.SolidSphereWithMass(0.1, 0.01))
    plant.AddJoint(PrismaticJoint("rail_y", plant.world_frame(), carriage.body_frame(), [0.0, 1.0, 0.0]))
    tilted = plant.AddFrame(
        FixedOffsetFrame("tilted", tool.body_frame(), RigidTransform(RotationMatrix.MakeXRotation(-theta)))
    )
    rail_z = plant.AddJoint(PrismaticJoint("rail_z", carriage.body_frame(), tilted, [0.0, 0.0, 1.0]))
    plant.Finalize()
    f = ExternallyAppliedSpatialForce()
    f.body_index, f.p_BoBq_B, f.F_Bq_W = tool.index(), np.zeros(3), SpatialForce(np.zeros(3), [0.0, 0.0, -50.0])
    src = b.AddSystem(ConstantValueSource(AbstractValue.Make([f])))
    b.Connect(src.get_output_port(), plant.get_applied_spatial_force_input_port())
    sim = Simulator(b.Build())
    ctx = plant.GetMyMutableContextFromRoot(sim.get_mutable_context())
    # Start centred with the bottom rim 1 mm inside the bore (below the opening).
    rail_z.set_translation(ctx, -cfg.chamfer_radius - 1e-3 + cfg.tool_length / 2)
    sim.AdvanceTo(0.6)
    X_WT = tool.EvalPoseInWorld(ctx)
    bottom = (X_WT @ np.array([0.0, 0.0, -cfg.tool_length / 2]))[2] + cfg.bore_depth  # above the seat
    if factor < 1:
        assert bottom < 1e-4  # seated (the rim spheres' sinking is ~µm)
    else:
        # Wedged: the bottom rim against one wall, the mouth ring's sphere centres on the opening
        # (between the bore's mouth z = -chamfer_radius and the top), the tool 5 mm short of its seat.
        ring = (X_WT @ RimSpheres(cfg).T)[2, cfg.rim_spheres :]
        assert -cfg.chamfer_radius <= ring.mean() <= 0.0
        assert bottom > 1e-3
